//! The back constraint (Lawrence & Quiñonero-Candela 2006): the latent points
//! are a regression of the inputs, kernel-based plus linear,
//! `X = K_bc A + Y_bc B` with `K_bc[i, j] = exp(−|y_i − y_j|² / 2ℓ²)` over the
//! leading `bc_dims` basis coordinates `Y_bc`, so the optimiser moves the
//! weights A and B (through the chain rule, `∂f/∂A = K_bc ∂f/∂X`,
//! `∂f/∂B = Y_bcᵀ ∂f/∂X`) and a new input maps in closed form,
//! `x* = Σ_j k(y*, y_j) A_j + Bᵀ y*`: N kernel values over a few dozen
//! coordinates per frame. The linear part carries the mapping between and
//! beyond the training inputs, where a kernel regression alone falls back to
//! zero. The width ℓ is a multiple of the median nearest-neighbour distance.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::strict_cholesky;
use crate::learn::error::{LearnError, check_dim};
use crate::learn::kernel::{exp_neg, exp_neg_all};
use crate::learn::points::{Points, sq_dist};

/// A fitted back-constraint mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct BackConstraint {
    /// Training inputs (N × bc_dims, leading basis coordinates).
    pub inputs: Points,
    /// `1/(2ℓ²)`.
    pub gamma: f64,
    /// Kernel regression weights A (N × Q).
    pub weights: Points,
    /// Linear weights B (bc_dims × Q).
    pub linear: Points,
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
        let gram = Mat::from_fn(n, n, |i, j| exp_neg(gamma * d2[(i, j)]));
        Ok(Self {
            inputs,
            gamma,
            gram,
        })
    }

    /// Weights (A, B) whose mapping reproduces `x0` at the training inputs:
    /// least squares for the linear part, kernel ridge regression (ridge
    /// `ridge`) of the rest.
    pub fn fit_weights(&self, x0: &Points, ridge: f64) -> Result<(Points, Points), LearnError> {
        let yb = self.inputs.to_mat();
        let d = yb.ncols();
        let mut gram_y = yb.transpose() * &yb;
        let scale = (0..d).map(|c| gram_y[(c, c)]).sum::<f64>() / d.max(1) as f64;
        for c in 0..d {
            gram_y[(c, c)] += 1e-9 * scale.max(1e-300);
        }
        let ly = strict_cholesky(&gram_y, "GPLVM back-constraint linear part")?;
        let x0m = x0.to_mat();
        let b: Mat<f64> = ly.solve(yb.transpose() * &x0m);
        let resid = &x0m - &yb * &b;
        let n = self.gram.nrows();
        let k = Mat::from_fn(n, n, |i, j| {
            self.gram[(i, j)] + if i == j { ridge } else { 0.0 }
        });
        let l = strict_cholesky(&k, "GPLVM back-constraint kernel")?;
        let a: Mat<f64> = l.solve(&resid);
        Ok((Points::from_mat(a.as_ref()), Points::from_mat(b.as_ref())))
    }

    /// `X = K_bc A + Y_bc B`.
    pub fn apply(&self, a: &Points, b: &Points) -> Points {
        let x = &self.gram * a.to_mat() + self.inputs.to_mat() * b.to_mat();
        Points::from_mat(x.as_ref())
    }

    /// `(∂f/∂A, ∂f/∂B) = (K_bc G, Y_bcᵀ G)` for `G = ∂f/∂X`.
    pub fn pull_back(&self, g: &Points) -> (Points, Points) {
        let gm = g.to_mat();
        let ga = &self.gram * &gm;
        let gb = self.inputs.to_mat().transpose() * &gm;
        (Points::from_mat(ga.as_ref()), Points::from_mat(gb.as_ref()))
    }

    /// Number of linear weights per latent dimension.
    pub fn dims(&self) -> usize {
        self.inputs.dim()
    }

    pub fn finish(self, weights: Points, linear: Points) -> BackConstraint {
        BackConstraint {
            inputs: self.inputs,
            gamma: self.gamma,
            weights,
            linear,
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
        let q = self.weights.dim();
        let mut out = vec![0.0; q];
        for (v, row) in y.iter().zip(self.linear.rows()) {
            for (o, b) in out.iter_mut().zip(row) {
                *o += v * b;
            }
        }
        let mut ks: Vec<f64> = self
            .inputs
            .rows()
            .map(|row| self.gamma * sq_dist(row, y))
            .collect();
        exp_neg_all(&mut ks);
        for (&k, w) in ks.iter().zip(self.weights.rows()) {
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
