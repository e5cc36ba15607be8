//! The settings of the learning methods as the configuration names them
//! (`[learn] reducer`, `kernel`, `[learn.gplvm]`, `[learn.sgplvm]`): plain
//! data, defined here so that the configuration does not depend on the
//! code that fits the methods; `learn` takes them as its hyperparameters.

/// Which reducer (`[learn] reducer`, `--reducer`); `sgplvm`, the shared
/// GPLVM, is a method of its own rather than a reducer + GP pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ReducerKind {
    Pca,
    Isomap,
    Lle,
    GplvmPca,
    GplvmLle,
    GplvmIsomap,
    Sgplvm,
}

/// One length scale for all inputs, or one per input (automatic relevance
/// determination).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthScales {
    Iso,
    Ard,
}

/// Which optimiser fits the GPLVM (`[learn.gplvm] optimizer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Optimizer {
    Scg,
    Lbfgs,
}

/// How a GPLVM is fitted (`[learn.gplvm]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GplvmSettings {
    /// Latent dimension Q.
    pub dims: usize,
    /// Columns of the target factor Ŷ.
    pub rank: usize,
    pub optimizer: Optimizer,
    pub max_iters: usize,
    /// Relative objective change that ends the optimisation.
    pub f_tol: f64,
    /// Exact objective up to this many training points, sparse above.
    pub exact_max: usize,
    /// Inducing points of the sparse bound.
    pub inducing: usize,
    /// Leading basis coordinates the back constraint's kernel sees.
    pub bc_dims: usize,
    /// Back-constraint kernel width, in median nearest-neighbour distances.
    pub bc_width: f64,
    /// Ridge of the back constraint's initial fit to the start embedding.
    pub bc_ridge: f64,
    /// L-BFGS iterations refining a new input's latent point by its
    /// likelihood (0: the back constraint alone).
    #[serde(default)]
    pub refine_iters: usize,
    /// Leading input coordinates that likelihood explains.
    #[serde(default)]
    pub refine_dims: usize,
    /// Training latents nearest the start that its posterior conditions on.
    #[serde(default)]
    pub refine_neighbors: usize,
}

/// Where the shared GPLVM's latents start (`[learn.sgplvm] init`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SgplvmInit {
    /// Shared columns: PCA of the two views side by side; private ones:
    /// PCA of each view's residual.
    Pca,
    /// Shared columns: the mean canonical variates of CCA; private ones:
    /// NCCA, each view's variance orthogonal to its canonical directions
    /// (the report's start, after Ek et al. 2008).
    Cca,
}

/// How the shared GPLVM is fitted (`[learn.sgplvm]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SgplvmSettings {
    /// Latent dimensions both views share.
    pub shared: usize,
    /// Latent dimensions only the image view sees.
    pub private_image: usize,
    /// Latent dimensions only the angle view sees.
    pub private_angles: usize,
    /// Leading basis coordinates forming the image view.
    pub image_dims: usize,
    /// How the latents start.
    pub init: SgplvmInit,
    pub optimizer: Optimizer,
    pub max_iters: usize,
    /// Relative objective change that ends the optimisation.
    pub f_tol: f64,
    /// Exact objectives up to this many training points, sparse above.
    pub exact_max: usize,
    /// Inducing points per view of the sparse bound.
    pub inducing: usize,
    /// Leading basis coordinates the back constraint's kernel sees.
    pub bc_dims: usize,
    /// Back-constraint kernel width, in median nearest-neighbour distances.
    pub bc_width: f64,
    /// Ridge of the back constraint's initial fit to the start latents.
    pub bc_ridge: f64,
}
