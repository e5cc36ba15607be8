//! Locally linear embedding (Roweis & Saul 2000), as scikit-learn's standard
//! method: reconstruction weights of each point from its k neighbours with
//! regularisation `reg · trace(C)`, then the bottom eigenvectors of
//! `M = (I − W)ᵀ(I − W)`, skipping the constant one. Out-of-sample points are
//! the same weighted combination of their training neighbours' embeddings.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::error::{LearnError, check_dim};
use super::linalg::{cholesky, sym_eigen};
use super::neighbors::{Neighbor, knn_graph, nearest};
use super::points::Points;
use super::reducer::Reducer;

/// A fitted (or, before `fit`, empty) LLE embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Lle {
    pub dims: usize,
    pub k: usize,
    pub reg: f64,
    /// Training inputs (basis coordinates).
    pub train: Points,
    /// Training embedding (N × dims).
    pub embedding: Points,
}

impl Lle {
    pub fn new(dims: usize, k: usize, reg: f64) -> Self {
        Self {
            dims,
            k,
            reg,
            train: Points::zeros(0, 0),
            embedding: Points::zeros(0, 0),
        }
    }
}

/// Barycentric weights (summing to 1) reconstructing `x` from `neighbors` of `train`.
fn weights(
    train: &Points,
    x: &[f64],
    neighbors: &[Neighbor],
    reg: f64,
) -> Result<Vec<f64>, LearnError> {
    let k = neighbors.len();
    let diffs: Vec<Vec<f64>> = neighbors
        .iter()
        .map(|&(j, _)| train.row(j).iter().zip(x).map(|(a, b)| a - b).collect())
        .collect();
    let mut c = Mat::from_fn(k, k, |a, b| {
        diffs[a]
            .iter()
            .zip(&diffs[b])
            .map(|(p, q)| p * q)
            .sum::<f64>()
    });
    let trace: f64 = (0..k).map(|a| c[(a, a)]).sum();
    let r = if trace > 0.0 { reg * trace } else { reg };
    for a in 0..k {
        c[(a, a)] += r;
    }
    let (l, _) = cholesky(c.as_ref(), "LLE local Gram matrix")?;
    let w: Mat<f64> = l.solve(Mat::<f64>::from_fn(k, 1, |_, _| 1.0));
    let sum: f64 = (0..k).map(|a| w[(a, 0)]).sum();
    Ok((0..k).map(|a| w[(a, 0)] / sum).collect())
}

impl Reducer for Lle {
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError> {
        let n = y.len();
        if n < self.dims + 2 || n <= self.k {
            return Err(LearnError::TooFew {
                what: format!("LLE to {} dims with k = {}", self.dims, self.k),
                need: (self.dims + 2).max(self.k + 1),
                got: n,
            });
        }
        let graph = knn_graph(y, self.k);
        let mut m = Mat::<f64>::zeros(n, n);
        for (i, nb) in graph.iter().enumerate() {
            let w = weights(y, y.row(i), nb, self.reg)?;
            // Row i of (I − W) as sparse (index, coefficient); M = Σ_i r_i r_iᵀ.
            let mut row: Vec<(usize, f64)> = vec![(i, 1.0)];
            row.extend(nb.iter().zip(&w).map(|(&(j, _), &w)| (j, -w)));
            for &(p, cp) in &row {
                for &(q, cq) in &row {
                    m[(p, q)] += cp * cq;
                }
            }
        }
        let (_, vectors) = sym_eigen(m.as_ref(), "LLE")?;
        drop(m);
        // Unit eigenvectors have entries of order 1/√N: scale to order 1.
        let s = (n as f64).sqrt();
        let emb = Points::new(
            n,
            self.dims,
            (0..n)
                .flat_map(|i| (1..=self.dims).map(move |c| (i, c)))
                .map(|(i, c)| vectors[(i, c)] * s)
                .collect(),
        );
        self.train = y.clone();
        self.embedding = emb.clone();
        Ok(emb)
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        check_dim("LLE input", self.train.dim(), y.len())?;
        let nb = nearest(&self.train, y, self.k, None);
        let w = weights(&self.train, y, &nb, self.reg)?;
        let mut out = vec![0.0; self.dims];
        for (&(j, _), w) in nb.iter().zip(&w) {
            for (o, e) in out.iter_mut().zip(self.embedding.row(j)) {
                *o += w * e;
            }
        }
        Ok(out)
    }

    fn dim(&self) -> usize {
        self.dims
    }
}
