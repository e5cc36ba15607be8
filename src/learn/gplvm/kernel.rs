//! The GPLVM covariance: squared exponential with one length scale per
//! latent dimension (ARD), plus a constant (bias) and white noise,
//! `k(a, b) = σf² exp(−½ Σ_q (a_q − b_q)²/ℓ_q²) + b + σw² [a = b]`, with
//! log hyperparameters `θ = [ln ℓ_1 … ln ℓ_Q, ln σf², ln b, ln σw²]`.
//! [`ArdBias::grad_cross`] contracts `∂f/∂K(A, B)` with the kernel's
//! derivatives in matrix form (O(|A||B|Q), never N×N derivative matrices),
//! for the inputs on both sides and the hyperparameters; the exact and the
//! sparse objectives both go through it.

use faer::{Mat, MatRef};

use crate::learn::kernel::exp_neg;
use crate::learn::points::Points;

/// SE-ARD + bias + white, log hyperparameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ArdBias {
    pub log_ell: Vec<f64>,
    pub log_sf2: f64,
    pub log_bias: f64,
    pub log_white: f64,
}

/// Gradients from one contraction: with respect to the rows of A, of B, and
/// to `[ln ℓ…, ln σf², ln b]` (white noise is the caller's: it lives on a diagonal).
pub struct CrossGrad {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub theta: Vec<f64>,
}

impl ArdBias {
    /// Number of hyperparameters for `q` latent dimensions.
    pub fn n_params(q: usize) -> usize {
        q + 3
    }

    pub fn params(&self) -> Vec<f64> {
        let mut p = self.log_ell.clone();
        p.extend([self.log_sf2, self.log_bias, self.log_white]);
        p
    }

    /// The kernel of `theta` (as from [`params`](Self::params)).
    pub fn from_params(theta: &[f64]) -> Self {
        let q = theta.len() - 3;
        Self {
            log_ell: theta[..q].to_vec(),
            log_sf2: theta[q],
            log_bias: theta[q + 1],
            log_white: theta[q + 2],
        }
    }

    pub fn sf2(&self) -> f64 {
        self.log_sf2.exp()
    }

    pub fn bias(&self) -> f64 {
        self.log_bias.exp()
    }

    pub fn white(&self) -> f64 {
        self.log_white.exp()
    }

    /// `1/ℓ_q²`.
    fn precisions(&self) -> Vec<f64> {
        self.log_ell.iter().map(|l| (-2.0 * l).exp()).collect()
    }

    /// The SE part `σf² exp(−½ Σ w_q (a_q − b_q)²)` between every row of `a` and `b`.
    pub fn se(&self, a: &Points, b: &Points) -> Mat<f64> {
        let w = self.precisions();
        let sf2 = self.sf2();
        Mat::from_fn(a.len(), b.len(), |i, j| {
            let d2: f64 = a
                .row(i)
                .iter()
                .zip(b.row(j))
                .zip(&w)
                .map(|((x, y), w)| w * (x - y) * (x - y))
                .sum();
            sf2 * exp_neg(0.5 * d2)
        })
    }

    /// Given `se = self.se(a, b)` and `w = ∂f/∂K(a, b)` (the bias included in
    /// K, white noise not), the gradient of f with respect to both inputs and
    /// the hyperparameters other than the white noise.
    pub fn grad_cross(
        &self,
        a: &Points,
        b: &Points,
        se: MatRef<'_, f64>,
        w: MatRef<'_, f64>,
    ) -> CrossGrad {
        let (na, nb, q) = (a.len(), b.len(), a.dim());
        let prec = self.precisions();
        // H = W ∘ K_se: every SE derivative is K_se times a polynomial in a − b.
        let h = Mat::from_fn(na, nb, |i, j| w[(i, j)] * se[(i, j)]);
        let am = a.to_mat();
        let bm = b.to_mat();
        let hb = &h * &bm; // na × q
        let hta = h.transpose() * &am; // nb × q
        let row_sum: Vec<f64> = (0..na).map(|i| (0..nb).map(|j| h[(i, j)]).sum()).collect();
        let col_sum: Vec<f64> = (0..nb).map(|j| (0..na).map(|i| h[(i, j)]).sum()).collect();
        let ga = Mat::from_fn(na, q, |i, c| {
            -prec[c] * (am[(i, c)] * row_sum[i] - hb[(i, c)])
        });
        let gb = Mat::from_fn(nb, q, |j, c| {
            prec[c] * (hta[(j, c)] - bm[(j, c)] * col_sum[j])
        });
        let mut theta = vec![0.0; q + 2];
        for c in 0..q {
            let sa: f64 = (0..na).map(|i| row_sum[i] * am[(i, c)] * am[(i, c)]).sum();
            let sb: f64 = (0..nb).map(|j| col_sum[j] * bm[(j, c)] * bm[(j, c)]).sum();
            let cross: f64 = (0..na).map(|i| am[(i, c)] * hb[(i, c)]).sum();
            theta[c] = prec[c] * (sa + sb - 2.0 * cross);
        }
        theta[q] = row_sum.iter().sum();
        let w_sum: f64 = (0..nb)
            .map(|j| (0..na).map(|i| w[(i, j)]).sum::<f64>())
            .sum();
        theta[q + 1] = self.bias() * w_sum;
        CrossGrad {
            a: ga,
            b: gb,
            theta,
        }
    }
}
