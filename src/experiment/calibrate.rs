//! The σ calibration of a method, fitted as `train` and `eval` both do it:
//! the training pairs split once more (whole trajectory segments or random
//! pairs, `learn.sigma_calibration`), a fresh copy of the method fitted on
//! one part and its predictions on the other compared with the truth. The
//! test pairs are never seen.

use std::collections::HashMap;

use anyhow::Context as _;
use serde::Serialize;

use crate::config::{Config, SigmaCalibration};
use crate::learn::calibration::Calibration;
use crate::learn::setup::{split_pairs, split_segments};
use crate::learn::{Method, Points};

/// What the calibration was fitted on and what it did there.
#[derive(Debug, Clone, Serialize)]
pub struct HeldOut {
    /// Pairs fitted on and held out.
    pub fit_pairs: usize,
    pub held_out_pairs: usize,
    /// Shares of the held-out errors, over all joints, within σ and 2σ of
    /// the method's own σ, and within σ' and the 95.4 % interval.
    pub coverage_before: [f64; 2],
    pub coverage_after: [f64; 2],
    /// Per joint: σ' = `scale` × σ, and the 95.4 % interval is ± `wide` × σ'.
    pub calibration: Calibration,
}

/// Fits `fresh` (an unfitted copy of the method) on part of the training
/// inputs `y` and angles `target` (rows in the order of `pairs`, their
/// indices in the dataset) and calibrates its σ on the rest; `None` when
/// `learn.sigma_calibration` is `off`.
pub fn held_out(
    cfg: &Config,
    fresh: &mut dyn Method,
    y: &Points,
    target: &Points,
    pairs: &[usize],
) -> anyhow::Result<Option<HeldOut>> {
    let fraction = cfg.learn.validation_fraction;
    let seed = cfg.seeds.learn_split ^ 0xca11;
    let (fit, val) = match cfg.learn.sigma_calibration {
        SigmaCalibration::Off => return Ok(None),
        SigmaCalibration::Segments => split_segments(
            pairs,
            cfg.dataset.frames_per_configuration as usize,
            fraction,
            seed,
        ),
        SigmaCalibration::Pairs => split_pairs(pairs, fraction, seed),
    };
    let row: HashMap<usize, usize> = pairs.iter().enumerate().map(|(r, &p)| (p, r)).collect();
    let rows = |ids: &[usize]| -> Vec<usize> { ids.iter().map(|p| row[p]).collect() };
    let (fit_rows, val_rows) = (rows(&fit), rows(&val));
    if fit_rows.len() < 2 {
        anyhow::bail!(
            "calibrating σ: {} training pairs leave {} to fit on (learn.validation_fraction {fraction}); more pairs or learn.sigma_calibration = \"off\"",
            pairs.len(),
            fit_rows.len()
        );
    }
    fresh
        .fit(&y.select(&fit_rows), &target.select(&fit_rows))
        .context("fitting the method on the calibration's fit part")?;
    let used = fresh.inputs_used().unwrap_or(y.dim()).min(y.dim());
    let (mut truth, mut pred, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
    for &r in &val_rows {
        let p = fresh.predict(&y.row(r)[..used])?;
        truth.push(target.row(r).to_vec());
        pred.push(p.mean);
        sigma.push(p.sigma);
    }
    let calibration = Calibration::fit(target.dim(), &truth, &pred, &sigma)?;
    let coverage_before = Calibration::default().coverages(&truth, &pred, &sigma);
    sigma.iter_mut().for_each(|s| calibration.apply(s));
    Ok(Some(HeldOut {
        fit_pairs: fit_rows.len(),
        held_out_pairs: val_rows.len(),
        coverage_before,
        coverage_after: calibration.coverages(&truth, &pred, &sigma),
        calibration,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::Knn;

    /// 400 pairs along a noisy 1-D trajectory: angle = 10 × input + noise.
    fn data() -> (Points, Points, Vec<usize>) {
        let n = 400;
        let noise = |k: usize| ((k * 7919) % 101) as f64 / 50.0 - 1.0;
        let y = Points::new(n, 1, (0..n).map(|k| k as f64 / 40.0).collect());
        let a = Points::new(
            n,
            1,
            (0..n).map(|k| k as f64 / 4.0 + 3.0 * noise(k)).collect(),
        );
        (y, a, (0..n).collect())
    }

    #[test]
    fn held_out_pairs_calibrate_sigma_and_off_fits_nothing() {
        let mut cfg = Config::embedded().unwrap();
        cfg.dataset.frames_per_configuration = 20;
        let (y, a, pairs) = data();
        for kind in [SigmaCalibration::Segments, SigmaCalibration::Pairs] {
            cfg.learn.sigma_calibration = kind;
            let h = held_out(&cfg, &mut Knn::new(4), &y, &a, &pairs)
                .unwrap()
                .expect("calibrated");
            assert_eq!(h.fit_pairs + h.held_out_pairs, 400, "{kind:?}");
            assert!(
                (50..=80).contains(&h.held_out_pairs),
                "{kind:?}: {}",
                h.held_out_pairs
            );
            let miss = |c: [f64; 2]| (c[0] - 0.6827).abs().max((c[1] - 0.9545).abs());
            assert!(
                miss(h.coverage_after) < 0.06,
                "{kind:?}: {:?}",
                h.coverage_after
            );
            assert!(
                miss(h.coverage_after) <= miss(h.coverage_before),
                "{kind:?}"
            );
        }
        cfg.learn.sigma_calibration = SigmaCalibration::Off;
        assert!(
            held_out(&cfg, &mut Knn::new(4), &y, &a, &pairs)
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn too_few_pairs_to_calibrate_is_an_error_that_names_the_way_out() {
        let cfg = Config::embedded().unwrap();
        let (y, a, _) = data();
        let (y, a) = (y.select(&[0, 1, 2]), a.select(&[0, 1, 2]));
        let e = held_out(&cfg, &mut Knn::new(4), &y, &a, &[0, 1, 2]).unwrap_err();
        assert!(format!("{e:#}").contains("sigma_calibration"), "{e:#}");
    }
}
