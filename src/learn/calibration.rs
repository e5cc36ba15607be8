//! Post-hoc calibration of the predictive σ, fitted on held-out residuals
//! (a validation split of the training pairs, never the test pairs),
//! stored in the model and applied to every prediction.
//!
//! The GP's σ comes from the kernel alone: where training inputs are dense
//! it is small even when the pairs there belong to several poses, so the
//! errors are heavier-tailed than a Gaussian of that σ, and no σ fixes both
//! ends: shrinking it to bring the 1σ share down to 68 % pushes the 2σ
//! share further below 95 %. (A floor and a term from the disagreement of
//! the nearest training pairs were tried on the lab scene's held-out
//! segments: their best fit still left 92.5 % within 2σ, see
//! `docs/results/calibration.md`.) So the calibrated predictive
//! distribution keeps the method's σ as its shape and takes its quantiles
//! from the held-out errors (Kuleshov et al., "Accurate uncertainties for
//! deep learning using calibrated regression", 2018), per joint:
//! `scale`, the share-68.3 % quantile of |error| / σ, makes `scale × σ`
//! the σ the model reports (68.3 % of held-out errors within it); `wide`,
//! the share-95.4 % quantile over the same, makes `wide × σ'` the interval
//! that holds 95.4 % of them, 2 for a Gaussian and more for a heavier tail.

use serde::Serialize;

use super::error::LearnError;

/// A Gaussian's share within 1σ and 2σ.
pub const NOMINAL: [f64; 2] = [0.682_689, 0.954_500];

/// Held-out errors a joint needs before its σ is calibrated on them.
pub const MIN_HELD_OUT: usize = 20;

/// One joint's correction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointCalibration {
    /// σ' = scale × σ.
    pub scale: f64,
    /// The 95.4 % interval is ± wide × σ'.
    pub wide: f64,
}

impl JointCalibration {
    pub const IDENTITY: Self = Self {
        scale: 1.0,
        wide: 2.0,
    };

    fn valid(&self) -> bool {
        self.scale.is_finite() && self.scale > 0.0 && self.wide.is_finite() && self.wide >= 1.0
    }
}

/// The correction of every learned joint's σ; empty is the identity (a
/// model trained without calibration). Serialised as its joints.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(transparent)]
pub struct Calibration {
    joints: Vec<JointCalibration>,
}

impl Calibration {
    /// From per-joint corrections; `None` when a scale is not finite and
    /// positive or a width not finite and at least 1.
    pub fn from_joints(joints: Vec<JointCalibration>) -> Option<Self> {
        joints
            .iter()
            .all(JointCalibration::valid)
            .then_some(Self { joints })
    }

    pub fn joints(&self) -> &[JointCalibration] {
        &self.joints
    }

    pub fn is_identity(&self) -> bool {
        self.joints.iter().all(|j| *j == JointCalibration::IDENTITY)
    }

    /// Calibrates `sigma` (one per learned joint) in place; NaN stays NaN.
    pub fn apply(&self, sigma: &mut [f64]) {
        for (s, j) in sigma.iter_mut().zip(&self.joints) {
            *s *= j.scale;
        }
    }

    /// The half-width of joint `j`'s 95.4 % interval, in units of its
    /// (calibrated) σ: 2 without calibration.
    pub fn wide(&self, j: usize) -> f64 {
        self.joints.get(j).map_or(2.0, |c| c.wide)
    }

    /// Shares of all joints' errors (`truth` − `pred`, rows of joints)
    /// within `sigma` and within the 95.4 % interval this calibration
    /// states (± 2σ for the identity); a NaN σ counts as outside.
    pub fn coverages(&self, truth: &[Vec<f64>], pred: &[Vec<f64>], sigma: &[Vec<f64>]) -> [f64; 2] {
        let (mut n, mut in1, mut in2) = (0usize, 0usize, 0usize);
        for ((t, p), s) in truth.iter().zip(pred).zip(sigma) {
            for j in 0..t.len() {
                let e = (t[j] - p[j]).abs();
                n += 1;
                in1 += usize::from(e <= s[j]);
                in2 += usize::from(e <= self.wide(j) * s[j]);
            }
        }
        let n = n.max(1) as f64;
        [in1 as f64 / n, in2 as f64 / n]
    }

    /// Fits one correction for each of `joints` joints on held-out
    /// predictions (`truth`, `pred`, `sigma`: one row per pair, one column
    /// per joint, degrees).
    pub fn fit(
        joints: usize,
        truth: &[Vec<f64>],
        pred: &[Vec<f64>],
        sigma: &[Vec<f64>],
    ) -> Result<Self, LearnError> {
        let mut out = Vec::with_capacity(joints);
        for j in 0..joints {
            let mut z: Vec<f64> = truth
                .iter()
                .zip(pred)
                .zip(sigma)
                .map(|((t, p), s)| (t[j] - p[j]).abs() / s[j])
                .filter(|z| z.is_finite())
                .collect();
            if z.len() < MIN_HELD_OUT {
                return Err(LearnError::Invalid(format!(
                    "calibrating σ of joint {j}: {} held-out predictions with a finite σ, need at least {MIN_HELD_OUT}: a larger dataset, a larger learn.validation_fraction, or learn.sigma_calibration = \"off\"",
                    z.len()
                )));
            }
            z.sort_by(f64::total_cmp);
            let [q1, q2] = NOMINAL.map(|p| quantile(&z, p));
            // An error-free held-out part (z all 0) says nothing of scale.
            let c = if q1 > 0.0 {
                JointCalibration {
                    scale: q1,
                    wide: (q2 / q1).max(1.0),
                }
            } else {
                JointCalibration::IDENTITY
            };
            out.push(c);
        }
        Ok(Self { joints: out })
    }
}

/// The `p` quantile of sorted `v` (linear between order statistics).
fn quantile(v: &[f64], p: f64) -> f64 {
    let x = p * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    let next = v.get(i + 1).copied().unwrap_or(v[i]);
    v[i] + f * (next - v[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A standard normal draw (Box–Muller).
    fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
        let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// Held-out (truth, prediction, σ) of one joint: truth 0, an error of
    /// `error(s, draw)` for claimed σ s and a standard normal draw.
    type HeldOut = (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>);

    fn residuals(n: usize, seed: u64, error: impl Fn(f64, f64) -> f64) -> HeldOut {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut h: HeldOut = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..n {
            let s: f64 = rng.random_range(0.2..3.0);
            let d = normal(&mut rng);
            h.0.push(vec![0.0]);
            h.1.push(vec![error(s, d)]);
            h.2.push(vec![s]);
        }
        h
    }

    /// Shares of `h`'s errors within the calibrated σ and 95.4 % interval.
    fn coverages(c: &Calibration, h: &HeldOut) -> [f64; 2] {
        let mut sigma = h.2.clone();
        sigma.iter_mut().for_each(|s| c.apply(s));
        c.coverages(&h.0, &h.1, &sigma)
    }

    fn fit(h: &HeldOut) -> Calibration {
        Calibration::fit(1, &h.0, &h.1, &h.2).unwrap()
    }

    #[test]
    fn an_overconfident_sigma_is_scaled_up_to_nominal_coverage_on_new_errors() {
        let c = fit(&residuals(4000, 7, |s, d| 2.0 * s * d));
        let j = c.joints()[0];
        assert!(
            (j.scale - 2.0).abs() < 0.1 && (j.wide - 2.0).abs() < 0.15,
            "{j:?}"
        );
        let [c1, c2] = coverages(&c, &residuals(4000, 8, |s, d| 2.0 * s * d));
        assert!(
            (c1 - NOMINAL[0]).abs() < 0.02 && (c2 - NOMINAL[1]).abs() < 0.01,
            "{c1} {c2}"
        );
    }

    #[test]
    fn a_heavy_tail_gets_a_wider_interval_than_two_sigma() {
        // One error in ten is five times larger than σ says: no one σ
        // covers both 68 % and 95 %, the quantiles do.
        let tail = |s: f64, d: f64| {
            let big = ((d.abs() * 1e6) as u64).is_multiple_of(10);
            s * d * if big { 5.0 } else { 1.0 }
        };
        let c = fit(&residuals(4000, 7, tail));
        assert!(c.wide(0) > 2.5, "{:?}", c.joints());
        let [c1, c2] = coverages(&c, &residuals(4000, 8, tail));
        assert!(
            (c1 - NOMINAL[0]).abs() < 0.02 && (c2 - NOMINAL[1]).abs() < 0.015,
            "{c1} {c2}"
        );
        let gaussian = Calibration::from_joints(vec![JointCalibration {
            wide: 2.0,
            ..c.joints()[0]
        }])
        .unwrap();
        let [_, g2] = coverages(&gaussian, &residuals(4000, 8, tail));
        assert!(g2 < NOMINAL[1] - 0.02, "±2σ' covers only {g2}");
    }

    #[test]
    fn too_few_held_out_pairs_are_an_error_and_bad_corrections_are_refused() {
        let h = residuals(10, 7, |s, d| s * d);
        let e = Calibration::fit(1, &h.0, &h.1, &h.2).unwrap_err();
        assert!(e.to_string().contains("need at least 20"), "{e}");
        let bad = |scale, wide| {
            Calibration::from_joints(vec![JointCalibration { scale, wide }]).is_none()
        };
        assert!(bad(-1.0, 2.0) && bad(f64::NAN, 2.0) && bad(1.0, 0.5) && !bad(0.5, 3.0));
        assert!(Calibration::default().is_identity());
        let mut nan = [f64::NAN];
        fit(&residuals(100, 7, |s, d| s * d)).apply(&mut nan);
        assert!(nan[0].is_nan());
    }
}
