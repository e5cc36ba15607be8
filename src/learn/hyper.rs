//! Hyperparameters by maximising the log marginal likelihood: L-BFGS in log
//! space inside bounds, from a default start and seeded random restarts, on a
//! seeded subset of the training points (an exact evaluation at N = 3645
//! costs a Cholesky plus an inverse, seconds each; at the subset size it is
//! milliseconds). The caller then solves on all points once.

use rand::Rng;
use rand::seq::index::sample;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::LearnError;
use super::kernel::{LengthScales, SeKernel};
use super::likelihood::log_marginal;
use super::optim::{LbfgsSettings, minimize_bounded};
use super::points::Points;

/// How hyperparameters are searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HyperSettings {
    pub kind: LengthScales,
    /// Points the likelihood is evaluated on (all when fewer).
    pub subset: usize,
    /// Optimisations from different starts (the first is the default start).
    pub restarts: usize,
    pub lbfgs: LbfgsSettings,
}

/// The fitted kernel, its log likelihood on the subset, and how much work it took.
#[derive(Debug, Clone)]
pub struct HyperFit {
    pub kernel: SeKernel,
    pub log_likelihood: f64,
    pub subset: usize,
    pub evaluations: usize,
}

/// Bounds in log space for standardised inputs and outputs.
fn bounds(n_ell: usize) -> (Vec<f64>, Vec<f64>) {
    let mut lo = vec![(0.05f64).ln(); n_ell];
    let mut hi = vec![(1000.0f64).ln(); n_ell];
    lo.extend([(1e-2f64).ln(), (1e-6f64).ln()]);
    hi.extend([(1e2f64).ln(), (1.0f64).ln()]);
    (lo, hi)
}

/// Fits the kernel of `settings.kind` to standardised inputs `x` and outputs `y`.
pub fn fit_kernel(
    x: &Points,
    y: &Points,
    settings: &HyperSettings,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<HyperFit, LearnError> {
    if x.len() < 2 {
        return Err(LearnError::TooFew {
            what: "GP hyperparameter fit".into(),
            need: 2,
            got: x.len(),
        });
    }
    let n_sub = settings.subset.clamp(2, x.len());
    let mut idx = sample(rng, x.len(), n_sub).into_vec();
    idx.sort_unstable();
    let (xs, ys) = (x.select(&idx), y.select(&idx));
    let dim = x.dim();
    // Standardised inputs: distances between points grow like √dim.
    let ell0 = (dim as f64).sqrt();
    let default = SeKernel::new(settings.kind, dim, ell0, 1.0, 1e-2);
    let (lo, hi) = bounds(default.log_ell.len());
    let mut best: Option<HyperFit> = None;
    let mut evaluations = 0;
    for r in 0..settings.restarts.max(1) {
        let start = if r == 0 {
            default.params()
        } else {
            let mut p: Vec<f64> = (0..default.log_ell.len())
                .map(|_| (ell0 * rng.random_range(0.3..3.0)).ln())
                .collect();
            p.push(rng.random_range(0.5f64..2.0).ln());
            p.push(rng.random_range((1e-4f64).ln()..(1e-1f64).ln()));
            p
        };
        let objective = |theta: &[f64]| -> Result<(f64, Vec<f64>), LearnError> {
            let (v, g) = log_marginal(&default.with_params(theta), &xs, &ys)?;
            Ok((-v, g.into_iter().map(|g| -g).collect()))
        };
        match minimize_bounded(objective, &start, &lo, &hi, &settings.lbfgs) {
            Ok(m) => {
                evaluations += m.evals;
                tracing::debug!(
                    restart = r,
                    lml = -m.f,
                    iters = m.iters,
                    stop = %m.stop,
                    "GP hyperparameter restart"
                );
                if best.as_ref().is_none_or(|b| -m.f > b.log_likelihood) {
                    best = Some(HyperFit {
                        kernel: default.with_params(&m.x),
                        log_likelihood: -m.f,
                        subset: n_sub,
                        evaluations: 0,
                    });
                }
            }
            Err(e) => {
                tracing::warn!(restart = r, error = %e, "GP hyperparameter restart failed at its start")
            }
        }
    }
    let mut best = best.ok_or_else(|| LearnError::NotPositiveDefinite {
        what: "GP kernel matrix at every hyperparameter start".into(),
        jitter: 1e-3,
    })?;
    best.evaluations = evaluations;
    Ok(best)
}
