//! The squared-exponential covariance with one length scale (`Iso`) or one
//! per input dimension (`Ard`), plus white noise:
//! `k(a, b) = σf² exp(−½ Σ_q (a_q − b_q)² / ℓ_q²) + σn² [a = b]`.
//! Hyperparameters live in log space, `θ = [ln ℓ…, ln σf², ln σn²]`, so the
//! optimiser works unconstrained and every gradient is with respect to them.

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

/// One length scale for all inputs, or one per input (automatic relevance
/// determination).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthScales {
    Iso,
    Ard,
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
