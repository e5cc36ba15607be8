//! The back constraint (Lawrence & Quiñonero-Candela 2006): the latent points
//! are a kernel-based regression of the inputs, `X = K_bc A` with
//! `K_bc[i, j] = exp(−|y_i − y_j|² / 2ℓ²)` over the leading `bc_dims` basis
//! coordinates, so the optimiser moves the weights A (through the chain rule,
//! `∂f/∂A = K_bc ∂f/∂X`) and a new input maps in closed form,
//! `x* = Σ_j k(y*, y_j) A_j`: N kernel values over a few dozen coordinates per
//! frame. The width ℓ is a multiple of the median nearest-neighbour distance.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::strict_cholesky;
use crate::learn::error::{LearnError, check_dim};
use crate::learn::points::{Points, sq_dist};

/// A fitted back-constraint mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct BackConstraint {
    /// Training inputs (N × bc_dims, leading basis coordinates).
    pub inputs: Points,
    /// `1/(2ℓ²)`.
    pub gamma: f64,
    /// Regression weights (N × Q).
    pub weights: Points,
}

/// The mapping being fitted: the N×N kernel matrix of the inputs.
pub struct BcGram {
    pub inputs: Points,
    pub gamma: f64,
    pub gram: Mat<f64>,
}

impl BcGram {
    /// Kernel matrix of the leading `dims` coordinates of `y`, width `width` ×
    /// the median nearest-neighbour distance.
    pub fn new(y: &Points, dims: usize, width: f64) -> Result<Self, LearnError> {
        let inputs = y.leading(dims);
        let n = inputs.len();
        if n < 2 {
            return Err(LearnError::TooFew {
                what: "GPLVM back constraint".into(),
                need: 2,
                got: n,
            });
        }
        let d2 = Mat::from_fn(n, n, |i, j| sq_dist(inputs.row(i), inputs.row(j)));
        let mut nn: Vec<f64> = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| d2[(i, j)])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        nn.sort_by(f64::total_cmp);
        let med = nn[n / 2].sqrt();
        if !(med > 0.0 && med.is_finite()) {
            return Err(LearnError::Invalid(
                "GPLVM back constraint: the median nearest-neighbour distance of the training inputs is zero (duplicate samples?)".into(),
            ));
        }
        let ell = width * med;
        let gamma = 0.5 / (ell * ell);
        let gram = Mat::from_fn(n, n, |i, j| (-gamma * d2[(i, j)]).exp());
        Ok(Self {
            inputs,
            gamma,
            gram,
        })
    }

    /// Weights whose mapping reproduces `x0` at the training inputs (kernel
    /// ridge regression, ridge `ridge`).
    pub fn fit_weights(&self, x0: &Points, ridge: f64) -> Result<Points, LearnError> {
        let n = self.gram.nrows();
        let k = Mat::from_fn(n, n, |i, j| {
            self.gram[(i, j)] + if i == j { ridge } else { 0.0 }
        });
        let l = strict_cholesky(&k, "GPLVM back-constraint kernel")?;
        let a: Mat<f64> = l.solve(x0.to_mat());
        Ok(Points::from_mat(a.as_ref()))
    }

    /// `K_bc A` (also the pull-back `K_bc ∂f/∂X`, the matrix being symmetric).
    pub fn apply(&self, a: &Points) -> Points {
        Points::from_mat((&self.gram * a.to_mat()).as_ref())
    }

    pub fn finish(self, weights: Points) -> BackConstraint {
        BackConstraint {
            inputs: self.inputs,
            gamma: self.gamma,
            weights,
        }
    }
}

impl BackConstraint {
    /// `x* = Σ_j k(y*, y_j) A_j` for basis coordinates `y` (its leading ones are used).
    pub fn map(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        let d = self.inputs.dim();
        if y.len() < d {
            check_dim("GPLVM input", d, y.len())?;
        }
        let y = &y[..d];
        let mut out = vec![0.0; self.weights.dim()];
        for (row, w) in self.inputs.rows().zip(self.weights.rows()) {
            let k = (-self.gamma * sq_dist(row, y)).exp();
            // Far neighbours contribute nothing measurable: skip the multiply-adds.
            if k > 1e-12 {
                for (o, w) in out.iter_mut().zip(w) {
                    *o += k * w;
                }
            }
        }
        Ok(out)
    }
}
