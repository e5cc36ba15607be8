//! `[learn]`: the reducers, the GP and how training splits and samples data.
//! Every tuned value here was chosen on a validation split of the training
//! set (`visroad eval --validation`), never on a test set.

use serde::Deserialize;

use super::methods::{GplvmSettings, LengthScales, ReducerKind, SgplvmSettings};
use super::validate::{Violation, count_within, fail};

/// `[learn]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnConfig {
    /// Reducer `visroad train` fits when `--reducer` is not given.
    pub reducer: ReducerKind,
    /// Dimension of the reduced space the GP regresses from.
    pub dims: usize,
    /// Components of the PCA basis every per-frame computation works in.
    pub basis_dims: usize,
    /// Power iterations of the randomized PCA of the training features.
    pub basis_power_iters: usize,
    /// Neighbours of the Isomap graph.
    pub isomap_neighbors: usize,
    /// Neighbours of LLE and its regulariser (times the local Gram trace).
    pub lle_neighbors: usize,
    pub lle_reg: f64,
    /// Neighbours of the kNN baseline.
    pub knn_neighbors: usize,
    /// GP kernel: `iso` (one length scale) or `ard` (one per input).
    pub kernel: LengthScales,
    /// One kernel shared by all joints (true) or one per joint.
    pub shared_hyperparameters: bool,
    /// Training points the hyperparameters are fitted on (seeded subset).
    pub hyper_subset: usize,
    /// Hyperparameter optimisations from different starts.
    pub hyper_restarts: usize,
    /// L-BFGS iteration cap per start.
    pub hyper_max_iters: usize,
    /// Nearest training points the predictive σ conditions on.
    pub variance_neighbors: usize,
    /// Train/test sizes of the seeded split when the dataset holds at least
    /// their sum (smaller datasets split 84/16).
    pub train: usize,
    pub test: usize,
    /// Share of the training split held out by `eval --validation`, and
    /// by the σ calibration.
    pub validation_fraction: f64,
    /// Which held-out pairs `train` and `eval` calibrate σ on
    /// ([`crate::learn::calibration`]): whole trajectory segments, random
    /// pairs, or none (σ stays the method's own).
    pub sigma_calibration: SigmaCalibration,
    /// A downscaled cell is part of a stored silhouette when the arm fills at least this share of it.
    pub silhouette_min_fill: f32,
    /// `[learn.gplvm]`
    pub gplvm: GplvmSettings,
    /// `[learn.sgplvm]`
    pub sgplvm: SgplvmSettings,
}

/// `learn.sigma_calibration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SigmaCalibration {
    /// Whole runs of `dataset.frames_per_configuration` consecutive pairs:
    /// held-out inputs lie off the training trajectories, as a goal does.
    Segments,
    /// A seeded choice of random pairs.
    Pairs,
    Off,
}

/// Neighbours any method conditions on: work per point.
pub const MAX_NEIGHBORS: usize = 10_000;
/// Points of a dense kernel matrix (hyperparameter subset, exact GPLVM,
/// inducing points): memory grows with their square.
pub const MAX_KERNEL_POINTS: usize = 10_000;
/// Optimiser iterations, restarts and power iterations: time.
pub const MAX_ITERATIONS: usize = 100_000;
/// Train and test sizes: a dataset's frame indices have six digits.
pub const MAX_PAIRS: usize = 1_000_000;

/// The upper bounds on every count that sizes the work of training.
fn check_work(l: &LearnConfig) -> Result<(), Violation> {
    let (g, s) = (&l.gplvm, &l.sgplvm);
    for (key, v, max) in [
        ("learn.basis_power_iters", l.basis_power_iters, 100),
        ("learn.isomap_neighbors", l.isomap_neighbors, MAX_NEIGHBORS),
        ("learn.lle_neighbors", l.lle_neighbors, MAX_NEIGHBORS),
        ("learn.knn_neighbors", l.knn_neighbors, MAX_NEIGHBORS),
        (
            "learn.variance_neighbors",
            l.variance_neighbors,
            MAX_NEIGHBORS,
        ),
        ("learn.hyper_subset", l.hyper_subset, MAX_KERNEL_POINTS),
        ("learn.hyper_restarts", l.hyper_restarts, 100),
        ("learn.hyper_max_iters", l.hyper_max_iters, MAX_ITERATIONS),
        ("learn.train", l.train, MAX_PAIRS),
        ("learn.test", l.test, MAX_PAIRS),
        ("learn.gplvm.max_iters", g.max_iters, MAX_ITERATIONS),
        ("learn.gplvm.exact_max", g.exact_max, MAX_KERNEL_POINTS),
        ("learn.gplvm.inducing", g.inducing, MAX_KERNEL_POINTS),
        ("learn.gplvm.refine_iters", g.refine_iters, MAX_ITERATIONS),
        (
            "learn.gplvm.refine_neighbors",
            g.refine_neighbors,
            MAX_NEIGHBORS,
        ),
        ("learn.sgplvm.max_iters", s.max_iters, MAX_ITERATIONS),
        ("learn.sgplvm.exact_max", s.exact_max, MAX_KERNEL_POINTS),
        ("learn.sgplvm.inducing", s.inducing, MAX_KERNEL_POINTS),
    ] {
        count_within(key, v, 0..=max)?;
    }
    Ok(())
}

/// Keys of one section that must be at least 1, at most `basis_dims`, and positive numbers.
fn check_keys(
    basis_dims: usize,
    nonzero: &[(&str, usize)],
    within_basis: &[(&str, usize)],
    positive: &[(&str, f64)],
) -> Result<(), Violation> {
    for &(key, v) in nonzero {
        if v == 0 {
            return fail(key, "must be at least 1");
        }
    }
    for &(key, v) in within_basis {
        if v > basis_dims {
            return fail(
                key,
                format!("must be at most learn.basis_dims ({basis_dims}), got {v}"),
            );
        }
    }
    for &(key, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return fail(key, format!("must be a positive number, got {v}"));
        }
    }
    Ok(())
}

/// Checks `[learn.gplvm]` against the basis it reduces.
fn validate_gplvm(g: &GplvmSettings, basis_dims: usize) -> Result<(), Violation> {
    if g.refine_iters > 0 {
        check_keys(
            basis_dims,
            &[
                ("learn.gplvm.refine_dims", g.refine_dims),
                ("learn.gplvm.refine_neighbors", g.refine_neighbors),
            ],
            &[("learn.gplvm.refine_dims", g.refine_dims)],
            &[],
        )?;
    }
    check_keys(
        basis_dims,
        &[
            ("learn.gplvm.dims", g.dims),
            ("learn.gplvm.rank", g.rank),
            ("learn.gplvm.max_iters", g.max_iters),
            ("learn.gplvm.inducing", g.inducing),
            ("learn.gplvm.bc_dims", g.bc_dims),
        ],
        &[
            ("learn.gplvm.dims", g.dims),
            ("learn.gplvm.rank", g.rank),
            ("learn.gplvm.bc_dims", g.bc_dims),
        ],
        &[
            ("learn.gplvm.f_tol", g.f_tol),
            ("learn.gplvm.bc_width", g.bc_width),
            ("learn.gplvm.bc_ridge", g.bc_ridge),
        ],
    )
}

/// Checks `[learn.sgplvm]` against the basis its image view and back constraint read.
fn validate_sgplvm(g: &SgplvmSettings, basis_dims: usize) -> Result<(), Violation> {
    check_keys(
        basis_dims,
        &[
            ("learn.sgplvm.shared", g.shared),
            ("learn.sgplvm.image_dims", g.image_dims),
            ("learn.sgplvm.max_iters", g.max_iters),
            ("learn.sgplvm.inducing", g.inducing),
            ("learn.sgplvm.bc_dims", g.bc_dims),
        ],
        &[
            ("learn.sgplvm.image_dims", g.image_dims),
            ("learn.sgplvm.bc_dims", g.bc_dims),
        ],
        &[
            ("learn.sgplvm.f_tol", g.f_tol),
            ("learn.sgplvm.bc_width", g.bc_width),
            ("learn.sgplvm.bc_ridge", g.bc_ridge),
        ],
    )
}

impl LearnConfig {
    pub(super) fn validate(&self) -> Result<(), Violation> {
        if self.dims == 0 || self.dims > self.basis_dims {
            return fail(
                "learn.dims",
                format!(
                    "must be between 1 and learn.basis_dims ({}), got {}",
                    self.basis_dims, self.dims
                ),
            );
        }
        if self.basis_dims == 0 || self.basis_dims > 2000 {
            return fail(
                "learn.basis_dims",
                format!("must be 1 to 2000, got {}", self.basis_dims),
            );
        }
        for (key, v) in [
            ("learn.isomap_neighbors", self.isomap_neighbors),
            ("learn.lle_neighbors", self.lle_neighbors),
            ("learn.knn_neighbors", self.knn_neighbors),
            ("learn.hyper_subset", self.hyper_subset),
            ("learn.hyper_restarts", self.hyper_restarts),
            ("learn.variance_neighbors", self.variance_neighbors),
            ("learn.train", self.train),
            ("learn.test", self.test),
        ] {
            if v == 0 {
                return fail(key, "must be at least 1");
            }
        }
        if self.hyper_subset < 2 {
            return fail("learn.hyper_subset", "must be at least 2");
        }
        if !(self.lle_reg.is_finite() && self.lle_reg > 0.0) {
            return fail(
                "learn.lle_reg",
                format!("must be a positive number, got {}", self.lle_reg),
            );
        }
        if !(self.validation_fraction > 0.0 && self.validation_fraction < 1.0) {
            return fail(
                "learn.validation_fraction",
                format!(
                    "must be between 0 and 1 (exclusive), got {}",
                    self.validation_fraction
                ),
            );
        }
        if !(self.silhouette_min_fill > 0.0 && self.silhouette_min_fill <= 1.0) {
            return fail(
                "learn.silhouette_min_fill",
                format!("must be in (0, 1], got {}", self.silhouette_min_fill),
            );
        }
        check_work(self)?;
        validate_gplvm(&self.gplvm, self.basis_dims)?;
        validate_sgplvm(&self.sgplvm, self.basis_dims)
    }
}
