//! The squared-exponential covariance with one length scale (`Iso`) or one
//! per input dimension (`Ard`), plus white noise:
//! `k(a, b) = σf² exp(−½ Σ_q (a_q − b_q)² / ℓ_q²) + σn² [a = b]`.
//! Hyperparameters live in log space, `θ = [ln ℓ…, ln σf², ln σn²]`, so the
//! optimiser works unconstrained and every gradient is with respect to them.

pub use crate::config::LengthScales;
use faer::{Mat, MatRef};

use super::points::{Points, sq_dist};

/// `e^{−x}` for `x ≥ 0`, exactly 0 past `x = 512` (`e^{−512}` ≈ 1e−222, far
/// below anything it is added to): libm's `exp` takes a slow special-case
/// path from |x| ≥ 512, and the kernel terms of far-away training points
/// land there on every prediction.
#[inline]
pub fn exp_neg(x: f64) -> f64 {
    if x > 512.0 { 0.0 } else { (-x).exp() }
}

/// `e^{−x}` of every element of `xs` (each ≥ 0 or NaN) in place, like
/// [`exp_neg`] to within 3e-16 relative: a polynomial the compiler
/// vectorises, with AVX2 and FMA when the CPU has them (detected at run
/// time; 5-8x libm's `exp` one value at a time). The per-frame kernel
/// vectors (thousands of values) go through it.
pub fn exp_neg_all(xs: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: both features were just detected.
        unsafe { exp_neg_all_avx2(xs) };
        return;
    }
    xs.iter_mut().for_each(|x| *x = exp_neg_poly::<false>(*x));
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn exp_neg_all_avx2(xs: &mut [f64]) {
    xs.iter_mut().for_each(|x| *x = exp_neg_poly::<true>(*x));
}

/// `e^{−x}` as `2^k e^r` with `k = round(−x log₂e)`, `|r| ≤ ln2/2` and a
/// degree-13 Taylor polynomial for `e^r` (truncation below 5e-18); 0 past
/// x = 708, where `e^{−x}` leaves the normal range.
#[inline(always)]
fn exp_neg_poly<const FMA: bool>(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1/13!, 1/12!, …, 1/0!
    const C: [f64; 14] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    let madd = |a: f64, b: f64, c: f64| if FMA { a.mul_add(b, c) } else { a * b + c };
    // Written so that NaN passes through (to a NaN result).
    let xc = if x > 708.0 { 708.0 } else { x };
    let shifted = -xc * std::f64::consts::LOG2_E + MAGIC;
    let k = shifted - MAGIC;
    let r = madd(-k, LN2_LO, madd(-k, LN2_HI, -xc));
    let mut p = C[0];
    for &c in &C[1..] {
        p = madd(p, r, c);
    }
    // The low bits of `shifted` hold k (−1022 ≤ k ≤ 0): 2^k from its exponent bits.
    let scale = f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52);
    if x > 708.0 { 0.0 } else { p * scale }
}

/// Squared exponential + white noise, log hyperparameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SeKernel {
    /// `ln ℓ`: one value (iso) or one per input dimension (ARD).
    pub log_ell: Vec<f64>,
    /// `ln σf²`, the signal variance.
    pub log_sf2: f64,
    /// `ln σn²`, the noise variance.
    pub log_sn2: f64,
}

impl SeKernel {
    /// The kernel for `dim` inputs of kind `kind` with all length scales `ell`.
    pub fn new(kind: LengthScales, dim: usize, ell: f64, sf2: f64, sn2: f64) -> Self {
        let n = match kind {
            LengthScales::Iso => 1,
            LengthScales::Ard => dim,
        };
        Self {
            log_ell: vec![ell.ln(); n],
            log_sf2: sf2.ln(),
            log_sn2: sn2.ln(),
        }
    }

    /// Number of hyperparameters.
    pub fn n_params(&self) -> usize {
        self.log_ell.len() + 2
    }

    /// `θ` as one vector.
    pub fn params(&self) -> Vec<f64> {
        let mut p = self.log_ell.clone();
        p.push(self.log_sf2);
        p.push(self.log_sn2);
        p
    }

    /// The same kind of kernel with hyperparameters `theta` (as from [`params`](Self::params)).
    pub fn with_params(&self, theta: &[f64]) -> Self {
        let n = self.log_ell.len();
        assert_eq!(theta.len(), n + 2, "SeKernel::with_params: wrong length");
        Self {
            log_ell: theta[..n].to_vec(),
            log_sf2: theta[n],
            log_sn2: theta[n + 1],
        }
    }

    pub fn sf2(&self) -> f64 {
        self.log_sf2.exp()
    }

    pub fn sn2(&self) -> f64 {
        self.log_sn2.exp()
    }

    /// `1/ℓ_q` for each of `dim` inputs.
    pub fn inv_ell(&self, dim: usize) -> Vec<f64> {
        match self.log_ell.len() {
            1 => vec![(-self.log_ell[0]).exp(); dim],
            n => {
                assert_eq!(n, dim, "ARD kernel of {n} length scales on {dim}-d inputs");
                self.log_ell.iter().map(|l| (-l).exp()).collect()
            }
        }
    }

    /// Inputs divided by their length scales: the kernel is then
    /// `σf² exp(−½ |ã − b̃|²)`, a plain distance per evaluation.
    pub fn scale(&self, x: &Points) -> Points {
        let inv = self.inv_ell(x.dim());
        let mut out = x.clone();
        for i in 0..out.len() {
            for (v, s) in out.row_mut(i).iter_mut().zip(&inv) {
                *v *= s;
            }
        }
        out
    }

    /// Like [`scale`](Self::scale) for one input.
    pub fn scale_one(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.inv_ell(x.len()))
            .map(|(v, s)| v * s)
            .collect()
    }

    /// Noise-free covariance between two already scaled inputs.
    pub fn se_scaled(&self, a: &[f64], b: &[f64]) -> f64 {
        self.sf2() * exp_neg(0.5 * sq_dist(a, b))
    }

    /// `K(X, X) + σn² I`.
    pub fn matrix(&self, x: &Points) -> Mat<f64> {
        let mut k = self.cross(x, x);
        let sn2 = self.sn2();
        for i in 0..x.len() {
            k[(i, i)] += sn2;
        }
        k
    }

    /// Noise-free `K(A, B)` (|A|×|B|).
    pub fn cross(&self, a: &Points, b: &Points) -> Mat<f64> {
        let (sa, sb) = (self.scale(a), self.scale(b));
        Mat::from_fn(a.len(), b.len(), |i, j| {
            self.se_scaled(sa.row(i), sb.row(j))
        })
    }

    /// `g_p = Σ_ij W_ij ∂K_ij/∂θ_p` for a symmetric `w`: the contraction every
    /// likelihood gradient needs, without forming the N×N derivative matrices.
    pub fn grad_traces(&self, x: &Points, w: MatRef<'_, f64>) -> Vec<f64> {
        let n = x.len();
        let d = x.dim();
        let s = self.scale(x);
        let n_ell = self.log_ell.len();
        let mut g = vec![0.0; self.n_params()];
        let sf2 = self.sf2();
        // Off-diagonal pairs counted twice (W and K symmetric); the diagonal
        // contributes only to σf² and σn² (its distances are zero).
        for i in 0..n {
            let si = s.row(i);
            for j in 0..i {
                let sj = s.row(j);
                let wk = 2.0 * w[(i, j)] * sf2 * exp_neg(0.5 * sq_dist(si, sj));
                g[n_ell] += wk;
                if n_ell == 1 {
                    g[0] += wk * sq_dist(si, sj);
                } else {
                    for q in 0..d {
                        let dq = si[q] - sj[q];
                        g[q] += wk * dq * dq;
                    }
                }
            }
            g[n_ell] += w[(i, i)] * sf2;
            g[n_ell + 1] += w[(i, i)] * self.sn2();
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vectorised_exponential_matches_libm() {
        let mut xs: Vec<f64> = (0..20_000).map(|i| i as f64 * 0.0371).collect();
        xs.extend([
            0.0,
            1e-300,
            0.5 * std::f64::consts::LN_2,
            707.9,
            708.0,
            708.1,
            1e6,
        ]);
        let mut got = xs.clone();
        exp_neg_all(&mut got);
        for (&x, &g) in xs.iter().zip(&got) {
            let want = (-x).exp();
            if x > 708.0 {
                assert_eq!(g, 0.0, "x = {x}");
            } else {
                assert!((g - want).abs() <= 3e-16 * want, "x = {x}: {g} vs {want}");
            }
            // The portable path agrees too.
            let p = exp_neg_poly::<false>(x);
            assert!(
                (p - g).abs() <= 3e-16 * want.max(f64::MIN_POSITIVE),
                "x = {x}"
            );
        }
        let mut nan = [f64::NAN];
        exp_neg_all(&mut nan);
        assert!(nan[0].is_nan(), "NaN in, NaN out");
    }
}
