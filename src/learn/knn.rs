//! The kNN baseline: angles as the inverse-distance-weighted mean of the k
//! nearest training samples in the PCA basis, σ as their weighted spread.
//! On a random split of a slowly moving sequence the nearest frames are
//! close in time, so this is already accurate: every other method must beat it.

use super::error::{LearnError, check_dim};
use super::gp::Prediction;
use super::method::Method;
use super::neighbors::nearest;
use super::points::Points;

/// k-nearest-neighbour regression.
#[derive(Debug, Clone, PartialEq)]
pub struct Knn {
    pub k: usize,
    pub train: Points,
    pub angles: Points,
}

impl Knn {
    pub fn new(k: usize) -> Self {
        Self {
            k: k.max(1),
            train: Points::zeros(0, 0),
            angles: Points::zeros(0, 0),
        }
    }
}

impl Method for Knn {
    fn name(&self) -> String {
        "knn".into()
    }

    fn fit(&mut self, y: &Points, angles: &Points) -> Result<(), LearnError> {
        check_dim("kNN angles (rows)", y.len(), angles.len())?;
        if y.is_empty() {
            return Err(LearnError::TooFew {
                what: "kNN".into(),
                need: 1,
                got: 0,
            });
        }
        self.train = y.clone();
        self.angles = angles.clone();
        Ok(())
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        check_dim("kNN input", self.train.dim(), y.len())?;
        Ok(y.to_vec())
    }

    fn predict_latent(&self, x: &[f64]) -> Result<Prediction, LearnError> {
        check_dim("kNN input", self.train.dim(), x.len())?;
        let nb = nearest(&self.train, x, self.k, None);
        let m = self.angles.dim();
        // An exact match gets all the weight instead of dividing by zero.
        let w: Vec<f64> = nb.iter().map(|&(_, d)| 1.0 / (d + 1e-12)).collect();
        let total: f64 = w.iter().sum();
        let mut mean = vec![0.0; m];
        for (&(i, _), w) in nb.iter().zip(&w) {
            for (s, a) in mean.iter_mut().zip(self.angles.row(i)) {
                *s += w / total * a;
            }
        }
        let mut var = vec![0.0; m];
        for (&(i, _), w) in nb.iter().zip(&w) {
            for ((v, a), mu) in var.iter_mut().zip(self.angles.row(i)).zip(&mean) {
                *v += w / total * (a - mu) * (a - mu);
            }
        }
        Ok(Prediction {
            mean,
            sigma: var.into_iter().map(f64::sqrt).collect(),
        })
    }
}
