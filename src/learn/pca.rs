//! Principal component analysis: exact (thin SVD of the centred data) for
//! small inputs, randomized (Halko, Martinsson & Tropp 2011: a Gaussian
//! sketch, power iterations, then the SVD of a small matrix) for the
//! N × 7175 training features, where only a few hundred components are kept.

use faer::linalg::solvers::Qr;
use faer::{Mat, MatRef};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::{LearnError, check_dim};
use super::points::Points;

/// Mean, orthonormal components (rows, by decreasing variance) and variances.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    pub mean: Vec<f64>,
    /// `r × D`, row k is the k-th principal direction.
    pub components: Points,
    /// Variance of the data along each component.
    pub variances: Vec<f64>,
}

/// Sketch parameters of the randomized algorithm.
#[derive(Debug, Clone, Copy)]
pub struct Randomized {
    pub oversample: usize,
    pub power_iters: usize,
    pub seed: u64,
}

/// `y`'s column means, and `y` less them.
pub(crate) fn centred(y: &Points) -> (Vec<f64>, Mat<f64>) {
    let n = y.len();
    let mut mean = vec![0.0; y.dim()];
    for r in y.rows() {
        for (m, v) in mean.iter_mut().zip(r) {
            *m += v;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n.max(1) as f64);
    let c = Mat::from_fn(n, y.dim(), |i, j| y.row(i)[j] - mean[j]);
    (mean, c)
}

fn thin_q(a: MatRef<'_, f64>) -> Mat<f64> {
    Qr::new(a).compute_thin_Q()
}

impl Pca {
    /// Exact PCA keeping `r` components (at most min(N, D)).
    pub fn fit_exact(y: &Points, r: usize) -> Result<Self, LearnError> {
        let (mean, c) = centred(y);
        let svd = c
            .thin_svd()
            .map_err(|_| LearnError::Decomposition { what: "PCA".into() })?;
        Ok(Self::from_svd(
            mean,
            svd.V(),
            svd.S().column_vector().iter().copied().collect(),
            r,
            y.len(),
        ))
    }

    /// Randomized PCA keeping `r` components.
    pub fn fit_randomized(y: &Points, r: usize, sketch: &Randomized) -> Result<Self, LearnError> {
        let (n, d) = (y.len(), y.dim());
        let l = (r + sketch.oversample).min(n).min(d);
        if l == n.min(d) {
            return Self::fit_exact(y, r);
        }
        let (mean, c) = centred(y);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(sketch.seed);
        let omega = Mat::from_fn(d, l, |_, _| -> f64 { StandardNormal.sample(&mut rng) });
        let mut q = thin_q((&c * &omega).as_ref());
        for _ in 0..sketch.power_iters {
            let qt = thin_q((c.transpose() * &q).as_ref());
            q = thin_q((&c * &qt).as_ref());
        }
        let b = q.transpose() * &c;
        let svd = b.thin_svd().map_err(|_| LearnError::Decomposition {
            what: "randomized PCA".into(),
        })?;
        Ok(Self::from_svd(
            mean,
            svd.V(),
            svd.S().column_vector().iter().copied().collect(),
            r,
            n,
        ))
    }

    fn from_svd(mean: Vec<f64>, v: MatRef<'_, f64>, s: Vec<f64>, r: usize, n: usize) -> Self {
        let r = r.min(s.len());
        let d = v.nrows();
        let mut comps = Vec::with_capacity(r * d);
        for k in 0..r {
            // Sign convention: the largest entry of each component is positive,
            // so a refit of the same data gives the same basis.
            let col = v.col(k);
            let (mut big, mut sign) = (0.0, 1.0);
            for i in 0..d {
                if col[i].abs() > big {
                    big = col[i].abs();
                    sign = col[i].signum();
                }
            }
            comps.extend((0..d).map(|i| sign * col[i]));
        }
        let denom = (n.max(2) - 1) as f64;
        Self {
            mean,
            components: Points::new(r, d, comps),
            variances: s[..r].iter().map(|s| s * s / denom).collect(),
        }
    }

    /// Number of components.
    pub fn dim(&self) -> usize {
        self.components.len()
    }

    /// Coordinates of `y` on the components.
    pub fn project(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        check_dim("PCA input", self.mean.len(), y.len())?;
        Ok(self
            .components
            .rows()
            .map(|c| {
                c.iter()
                    .zip(y.iter().zip(&self.mean))
                    .map(|(c, (v, m))| c * (v - m))
                    .sum()
            })
            .collect())
    }

    /// Coordinates of every row of `y`.
    pub fn project_all(&self, y: &Points) -> Result<Points, LearnError> {
        let mut out = Vec::with_capacity(y.len() * self.dim());
        for r in y.rows() {
            out.extend(self.project(r)?);
        }
        Ok(Points::new(y.len(), self.dim(), out))
    }
}
