//! The PCA basis of the training features: a few hundred components of the
//! N × 7175 feature matrix (randomized PCA), stored in f32. Every frame is
//! projected once (r · 7175 multiply-adds); reducers, neighbour searches and
//! kernels then work on the r coordinates, never on the training matrix.

use super::error::{LearnError, check_dim};
use super::pca::{Pca, Randomized};
use super::points::Points;

/// Mean and orthonormal components of the training features.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    pub mean: Vec<f32>,
    /// `r × D` row-major.
    pub components: Vec<f32>,
    pub variances: Vec<f64>,
}

impl Basis {
    /// Fits `r` components to `n` feature vectors of dimension `d` (row-major `features`).
    pub fn fit(
        features: &[f32],
        n: usize,
        d: usize,
        r: usize,
        sketch: &Randomized,
    ) -> Result<Self, LearnError> {
        check_dim("feature matrix (values)", n * d, features.len())?;
        if n < 2 {
            return Err(LearnError::TooFew {
                what: "PCA basis".into(),
                need: 2,
                got: n,
            });
        }
        let y = Points::new(n, d, features.iter().map(|&v| f64::from(v)).collect());
        let pca = Pca::fit_randomized(&y, r, sketch)?;
        Ok(Self::from_pca(&pca))
    }

    pub fn from_pca(pca: &Pca) -> Self {
        Self {
            mean: pca.mean.iter().map(|&v| v as f32).collect(),
            components: pca
                .components
                .as_slice()
                .iter()
                .map(|&v| v as f32)
                .collect(),
            variances: pca.variances.clone(),
        }
    }

    /// Input dimension (7175 by default).
    pub fn input_dim(&self) -> usize {
        self.mean.len()
    }

    /// Number of components.
    pub fn dim(&self) -> usize {
        self.variances.len()
    }

    /// Basis coordinates of one feature vector.
    pub fn project(&self, y: &[f32]) -> Result<Vec<f64>, LearnError> {
        self.project_first(y, None)
    }

    /// The first `k` basis coordinates of one feature vector (`None` or a
    /// `k` beyond the basis: all), as a method's `inputs_used` asks.
    pub fn project_first(&self, y: &[f32], k: Option<usize>) -> Result<Vec<f64>, LearnError> {
        let d = self.input_dim();
        check_dim("feature vector", d, y.len())?;
        let k = k.unwrap_or(usize::MAX).min(self.dim());
        let centred: Vec<f32> = y.iter().zip(&self.mean).map(|(v, m)| v - m).collect();
        Ok(self
            .components
            .chunks_exact(d)
            .take(k)
            .map(|c| dot_f32(c, &centred))
            .collect())
    }

    /// Basis coordinates of `n` row-major feature vectors.
    pub fn project_all(&self, features: &[f32], n: usize) -> Result<Points, LearnError> {
        let d = self.input_dim();
        check_dim("feature matrix (values)", n * d, features.len())?;
        let mut out = Vec::with_capacity(n * self.dim());
        for y in features.chunks_exact(d.max(1)) {
            out.extend(self.project(y)?);
        }
        Ok(Points::new(n, self.dim(), out))
    }
}

/// Dot product in eight f32 lanes (vectorises), summed in f64.
fn dot_f32(a: &[f32], b: &[f32]) -> f64 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| f64::from(x * y))
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().map(|&v| f64::from(v)).sum::<f64>() + tail
}
