//! Out-of-sample refinement (issue item 4, off unless `refine_iters` > 0):
//! from the back constraint's `x₀ = g(y*)`, a few L-BFGS steps on the point
//! objective `f(x) = (k/2) ln σ²(x) + ‖y* − μ(x)‖² / 2σ²(x)`, the negative log
//! density of the new input's leading k coordinates under the fitted
//! GPLVM's kernel. The columns of Y are independent given X, so the leading
//! k of them have an exact marginal: k trades per-frame cost against how
//! much of the input the refinement explains. No N(0, I) prior term: the
//! training latents are the back constraint's images, not free points under
//! that prior, and with it every latent coordinate shrank towards zero on
//! the validation split (rms ≈ 1.4 → 1.1), most those the input kernel
//! ignores (without the prior they do not move at all), although the angle
//! GP reads them: 5.2° instead of 1.2°.
//!
//! μ and σ² are the exact GP posterior conditioned on the `neighbors`
//! training latents nearest x₀ (in the kernel's length-scale metric), a
//! per-query inducing set like the angle GP's σ: the sparse bound's
//! posterior over its M inducing inputs is too smooth to place a point
//! between neighbouring training frames, while the exact one interpolates
//! them. A query costs a |L|³/3 Cholesky, then per evaluation |L| kernel
//! values, two |L| × k products and one |L|² quadratic form.
//!
//! On this project's data it does not help: steps of ≈ 0.7 in the 30-d
//! latent space that barely change the input likelihood move the angle GP's
//! prediction by degrees, even for inputs next to a training input (docs/results/learning.md,
//! Learning II).

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::kernel::ArdBias;
use super::posterior::ViewPosterior;
use super::strict_cholesky;
use crate::learn::error::{LearnError, check_dim};
use crate::learn::kernel::exp_neg;
use crate::learn::linalg::spd_inverse;
use crate::learn::neighbors::nearest;
use crate::learn::optim::{LbfgsSettings, minimize};
use crate::learn::points::Points;

/// The fitted GPLVM's data for the point objective, and how far to optimise it.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// Training latents (N × Q).
    pub latents: Points,
    /// Their inputs' leading k coordinates, centred (N × k).
    pub inputs: Points,
    /// The training mean of those coordinates.
    pub centre: Vec<f64>,
    pub kernel: ArdBias,
    /// Training latents each query's posterior conditions on.
    pub neighbors: usize,
    /// L-BFGS iterations per input.
    pub iters: usize,
    /// `latents` divided by the length scales (for the neighbour search).
    scaled: Points,
}

fn scale(x: &[f64], kernel: &ArdBias) -> Vec<f64> {
    x.iter()
        .zip(&kernel.log_ell)
        .map(|(v, l)| v * (-l).exp())
        .collect()
}

impl Refinement {
    /// The refinement of a GPLVM with training latents `latents`, the
    /// leading k coordinates of its training inputs `inputs`, kernel `kernel`.
    pub fn new(
        latents: Points,
        inputs: &Points,
        kernel: ArdBias,
        neighbors: usize,
        iters: usize,
    ) -> Result<Self, LearnError> {
        check_dim(
            "GPLVM refinement latents",
            kernel.log_ell.len(),
            latents.dim(),
        )?;
        if inputs.len() != latents.len() || inputs.is_empty() {
            return Err(LearnError::Invalid(format!(
                "GPLVM refinement: {} inputs for {} training latents",
                inputs.len(),
                latents.len()
            )));
        }
        let centre: Vec<f64> = (0..inputs.dim())
            .map(|c| inputs.rows().map(|r| r[c]).sum::<f64>() / inputs.len() as f64)
            .collect();
        let centred = inputs
            .rows()
            .flat_map(|r| r.iter().zip(&centre).map(|(v, m)| v - m))
            .collect();
        let centred = Points::new(inputs.len(), inputs.dim(), centred);
        Ok(Self::from_parts(
            latents, centred, centre, kernel, neighbors, iters,
        ))
    }

    /// From the stored parts (a model file's, shapes already checked).
    pub fn from_parts(
        latents: Points,
        inputs: Points,
        centre: Vec<f64>,
        kernel: ArdBias,
        neighbors: usize,
        iters: usize,
    ) -> Self {
        let scaled = latents.rows().flat_map(|r| scale(r, &kernel)).collect();
        Self {
            scaled: Points::new(latents.len(), latents.dim(), scaled),
            inputs,
            latents,
            centre,
            kernel,
            neighbors: neighbors.max(1),
            iters,
        }
    }

    /// Input coordinates the objective reads (k).
    pub fn dims(&self) -> usize {
        self.centre.len()
    }

    /// The exact posterior of the centred inputs given the training latents nearest `x0`.
    pub fn local_posterior(&self, x0: &[f64]) -> Result<ViewPosterior, LearnError> {
        let near: Vec<usize> =
            nearest(&self.scaled, &scale(x0, &self.kernel), self.neighbors, None)
                .into_iter()
                .map(|(i, _)| i)
                .collect();
        let x = self.latents.select(&near);
        let y = self.inputs.select(&near).to_mat();
        let kern = &self.kernel;
        let (bias, s2) = (kern.bias(), kern.white());
        let se = kern.se(&x, &x);
        let n = x.len();
        let k = Mat::from_fn(n, n, |i, j| {
            se[(i, j)] + bias + if i == j { s2 } else { 0.0 }
        });
        let l = strict_cholesky(&k, "GPLVM refinement K")?;
        let w: Mat<f64> = l.solve(&y);
        Ok(ViewPosterior {
            inputs: x,
            kernel: kern.clone(),
            weights: Points::from_mat(w.as_ref()),
            cov: Points::from_mat(spd_inverse(&l).as_ref()),
        })
    }

    /// `f(x)` and `∂f/∂x` under posterior `p` for input coordinates `y`
    /// (its leading k are used).
    pub fn objective(&self, p: &ViewPosterior, y: &[f64], x: &[f64]) -> (f64, Vec<f64>) {
        let (q, k) = (x.len(), self.dims());
        let kern = &p.kernel;
        let prec: Vec<f64> = kern.log_ell.iter().map(|l| (-2.0 * l).exp()).collect();
        let (sf2, bias) = (kern.sf2(), kern.bias());
        let se: Vec<f64> = p
            .inputs
            .rows()
            .map(|u| {
                let d2: f64 = u
                    .iter()
                    .zip(x)
                    .zip(&prec)
                    .map(|((u, x), w)| w * (u - x) * (u - x))
                    .sum();
                sf2 * exp_neg(0.5 * d2)
            })
            .collect();
        let kv: Vec<f64> = se.iter().map(|s| s + bias).collect();
        let mut resid: Vec<f64> = y[..k]
            .iter()
            .zip(&self.centre)
            .map(|(y, c)| y - c)
            .collect();
        for (ki, w) in kv.iter().zip(p.weights.rows()) {
            for (r, w) in resid.iter_mut().zip(w) {
                *r -= ki * w;
            }
        }
        let ck: Vec<f64> = p
            .cov
            .rows()
            .map(|row| row.iter().zip(&kv).map(|(c, k)| c * k).sum())
            .collect();
        let quad: f64 = ck.iter().zip(&kv).map(|(c, k)| c * k).sum();
        let latent_var = sf2 + bias - quad;
        // Clamped at zero as the posterior's predict: no variance gradient there.
        let (s, dvar) = if latent_var > 0.0 {
            (latent_var + kern.white(), 1.0)
        } else {
            (kern.white(), 0.0)
        };
        let rr: f64 = resid.iter().map(|r| r * r).sum();
        let kf = k as f64;
        let value = 0.5 * kf * s.ln() + 0.5 * rr / s;
        let df_ds = 0.5 * kf / s - 0.5 * rr / (s * s);
        let mut grad = vec![0.0; q];
        for (i, (u, w)) in p.inputs.rows().zip(p.weights.rows()).enumerate() {
            let wr: f64 = w.iter().zip(&resid).map(|(w, r)| w * r).sum();
            let df_dk = -wr / s - 2.0 * dvar * df_ds * ck[i];
            let h = df_dk * se[i];
            for c in 0..q {
                grad[c] -= h * prec[c] * (x[c] - u[c]);
            }
        }
        (value, grad)
    }

    /// x refined from `x0` for input coordinates `y`.
    pub fn refine(&self, y: &[f64], x0: Vec<f64>) -> Result<Vec<f64>, LearnError> {
        if y.len() < self.dims() {
            check_dim("GPLVM input", self.dims(), y.len())?;
        }
        check_dim("GPLVM latent point", self.latents.dim(), x0.len())?;
        if self.iters == 0 {
            return Ok(x0);
        }
        let p = self.local_posterior(&x0)?;
        let settings = LbfgsSettings {
            max_iters: self.iters,
            memory: 5,
            grad_tol: 1e-6,
            f_tol: 1e-9,
        };
        let m = minimize(
            |x: &[f64]| Ok::<_, LearnError>(self.objective(&p, y, x)),
            &x0,
            &settings,
            &mut |_, _| {},
        )?;
        Ok(m.x)
    }
}
