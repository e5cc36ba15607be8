//! Learning: from feature vectors to joint angles with uncertainty.
//!
//! The training features (N × 7175) are first projected on a PCA basis of a
//! few hundred components ([`Basis`]); every reducer, neighbour search and
//! kernel then works in that basis, so nothing scans the N × 7175 matrix per
//! frame. A [`Reducer`] (PCA, Isomap, LLE) maps basis coordinates to a
//! low-dimensional embedding with an out-of-sample `transform`; GP regression
//! ([`Gp`]) maps the embedding to angles ± σ. Methods compared by `eval`
//! (reducer + GP pipelines, the kNN baseline, and the shared GPLVM, which
//! predicts angles itself) share the [`Method`] trait.

mod basis;
pub mod calibration;
mod error;
pub mod features;
pub mod gating;
mod gp;
pub mod gplvm;
mod hyper;
mod isomap;
mod kernel;
mod knn;
mod likelihood;
pub(crate) mod linalg;
mod lle;
mod method;
pub mod metrics;
pub mod model;
pub(crate) mod neighbors;

mod optim;
mod pca;
pub mod plots;
mod points;
pub mod progress;
mod reducer;
mod scg;
pub mod setup;
mod silhouette;
mod standardise;
pub mod synthetic;

pub use basis::Basis;
pub use error::LearnError;
pub use gp::{Gp, GpFitReport, GpGroup, GpSettings, Prediction};
pub use gplvm::shared::{Sgplvm, SgplvmInit, SgplvmSettings};
pub use gplvm::{Gplvm, GplvmSettings, Optimizer};
pub use hyper::{HyperFit, HyperSettings, fit_kernel};
pub use isomap::Isomap;
pub use kernel::{LengthScales, SeKernel};
pub use knn::Knn;
pub use likelihood::log_marginal;
pub use lle::Lle;
pub use method::{AnyMethod, Method, Pipeline};
pub use model::{Model, ModelError};
pub use neighbors::{Neighbor, knn_graph, nearest};
pub use optim::{LbfgsSettings, Minimum, Stop, minimize, minimize_bounded};
pub use pca::{Pca, Randomized};
pub use points::{Points, sq_dist};
pub use reducer::{AnyReducer, PcaReducer, Reducer, ReducerKind};
pub use scg::{ScgSettings, scg};
pub use silhouette::Silhouettes;
pub use standardise::Standardiser;

#[cfg(test)]
mod tests;
