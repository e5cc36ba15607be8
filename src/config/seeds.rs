//! Every seed the program draws randomness from.

use serde::Deserialize;

/// `[seeds]`
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seeds {
    /// Trajectories and samples of synthesized datasets.
    pub dataset: u64,
    /// Simulator sensor noise.
    pub sim_noise: u64,
    /// Byte faults (drops, bit flips) of the simulated CRS controller.
    pub crs_sim: u64,
    /// Background subtractor models (ViBe's random sampling), one stream per camera.
    pub vibe: u64,
    /// Sparse random projection matrices, one stream per camera and stage.
    pub projection: u64,
    /// Train/test (and validation) split of `visroad train` and `eval`.
    pub learn_split: u64,
    /// Randomized PCA sketch of the training features.
    pub learn_basis: u64,
    /// GP hyperparameter subset, restarts and inducing points.
    pub learn_gp: u64,
    /// k-means++ seeding of the report roadmap's clusters.
    pub kmeans: u64,
}
