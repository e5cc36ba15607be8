//! The GP posterior of one GPLVM view at a new latent point, for the
//! objective it was fitted with. Both forms reduce to `μ* = k*ᵀ W`,
//! `σ*² = k** − k*ᵀ C k* + σw²` over a set of inputs U, with
//! `k* = K(U, x*)`: exact (U = X, `W = K⁻¹Ŷ`, `C = K⁻¹`) or the sparse
//! bound's (Titsias 2009; U = Z, `W = σ⁻² P⁻¹ΦŶ`, `C = K_mm⁻¹ − P⁻¹` with
//! `P = K_mm + σ⁻²ΦΦᵀ`, `Φ = K(Z, X)`). A query costs |U| kernel values and
//! one |U|² quadratic form.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::kernel::ArdBias;
use super::{Targets, strict_cholesky};
use crate::learn::error::{LearnError, check_dim};
use crate::learn::linalg::spd_inverse;
use crate::learn::points::Points;

/// A view's predictive distribution (in its centred target units).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewPosterior {
    /// U: the training latents (exact) or the inducing inputs (sparse).
    pub inputs: Points,
    pub kernel: ArdBias,
    /// W (|U| × view columns).
    pub weights: Points,
    /// C (|U| × |U|).
    pub cov: Points,
}

impl ViewPosterior {
    /// The posterior of targets `t` at latents `x` under `kern`: exact
    /// without inducing inputs `z`, the sparse bound's with them (`jitter` on
    /// K_mm's diagonal, as in the fit).
    pub fn new(
        t: &Targets,
        x: &Points,
        z: Option<&Points>,
        kern: &ArdBias,
        jitter: f64,
    ) -> Result<Self, LearnError> {
        let (bias, s2) = (kern.bias(), kern.white());
        let (inputs, w, c) = match z {
            None => {
                let n = x.len();
                let se = kern.se(x, x);
                let k = Mat::from_fn(n, n, |i, j| {
                    se[(i, j)] + bias + if i == j { s2 } else { 0.0 }
                });
                let l = strict_cholesky(&k, "GPLVM view posterior K")?;
                let w: Mat<f64> = l.solve(&t.factor);
                (x.clone(), w, spd_inverse(&l))
            }
            Some(z) => {
                let m = z.len();
                let se_mm = kern.se(z, z);
                let kmm = Mat::from_fn(m, m, |i, j| {
                    se_mm[(i, j)] + bias + if i == j { jitter } else { 0.0 }
                });
                let se_mn = kern.se(z, x);
                let phi = Mat::from_fn(m, x.len(), |i, j| se_mn[(i, j)] + bias);
                let c = &phi * phi.transpose();
                let p = Mat::from_fn(m, m, |i, j| kmm[(i, j)] + c[(i, j)] / s2);
                let lp = strict_cholesky(&p, "GPLVM view posterior P")?;
                let lm = strict_cholesky(&kmm, "GPLVM view posterior K_mm")?;
                let mut w: Mat<f64> = lp.solve(&phi * &t.factor);
                w *= faer::Scale(1.0 / s2);
                (z.clone(), w, &spd_inverse(&lm) - &spd_inverse(&lp))
            }
        };
        Ok(Self {
            inputs,
            kernel: kern.clone(),
            weights: Points::from_mat(w.as_ref()),
            cov: Points::from_mat(c.as_ref()),
        })
    }

    /// Latent dimension.
    pub fn dim(&self) -> usize {
        self.inputs.dim()
    }

    /// Mean (per view column) and standard deviation (of a noisy
    /// observation, the same for every column) at latent point `x`.
    pub fn predict(&self, x: &[f64]) -> Result<(Vec<f64>, f64), LearnError> {
        check_dim("GPLVM view latent point", self.dim(), x.len())?;
        let q = Points::new(1, x.len(), x.to_vec());
        let bias = self.kernel.bias();
        let se = self.kernel.se(&self.inputs, &q);
        let k: Vec<f64> = (0..self.inputs.len()).map(|i| se[(i, 0)] + bias).collect();
        let mut mean = vec![0.0; self.weights.dim()];
        for (ki, w) in k.iter().zip(self.weights.rows()) {
            for (m, w) in mean.iter_mut().zip(w) {
                *m += ki * w;
            }
        }
        let quad: f64 = self
            .cov
            .rows()
            .zip(&k)
            .map(|(row, ki)| ki * row.iter().zip(&k).map(|(c, kj)| c * kj).sum::<f64>())
            .sum();
        let var = (self.kernel.sf2() + bias - quad).max(0.0) + self.kernel.white();
        Ok((mean, var.sqrt()))
    }
}
