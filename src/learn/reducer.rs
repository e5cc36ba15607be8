//! The reducer interface — `fit(Y) → X` on the training set, `transform(y*)
//! → x*` for a new sample, `dim()` — and the reducers a model file can hold.
//! Inputs are coordinates in the PCA basis of the training features.

use super::error::LearnError;
use super::gplvm::Gplvm;
use super::isomap::Isomap;
use super::lle::Lle;
use super::pca::Pca;
use super::points::Points;
pub use crate::config::ReducerKind;

/// A non-linear (or linear) dimensionality reduction with an out-of-sample mapping.
pub trait Reducer {
    /// Fits on the training inputs (one sample per row) and returns their embedding.
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError>;
    /// The embedding of a new input.
    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError>;
    /// Dimension of the embedding.
    fn dim(&self) -> usize;
    /// How many leading input coordinates `transform` reads (`None`: all),
    /// so the basis projection can skip the rest: per frame it is the
    /// largest read of the online path (300 × 7175 f32 = 8.6 MB).
    fn inputs_used(&self) -> Option<usize> {
        None
    }
}

/// PCA to `dims` components as a reducer.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaReducer {
    pub dims: usize,
    pub pca: Pca,
}

impl PcaReducer {
    pub fn new(dims: usize) -> Self {
        Self {
            dims,
            pca: Pca {
                mean: Vec::new(),
                components: Points::zeros(0, 0),
                variances: Vec::new(),
            },
        }
    }
}

impl Reducer for PcaReducer {
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError> {
        self.pca = Pca::fit_exact(y, self.dims)?;
        if self.pca.dim() < self.dims {
            return Err(LearnError::TooFew {
                what: format!("PCA to {} dims", self.dims),
                need: self.dims,
                got: self.pca.dim(),
            });
        }
        self.pca.project_all(y)
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        self.pca.project(y)
    }

    fn dim(&self) -> usize {
        self.dims
    }
}

impl ReducerKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Pca => "pca",
            Self::Isomap => "isomap",
            Self::Lle => "lle",
            Self::GplvmPca => "gplvm-pca",
            Self::GplvmLle => "gplvm-lle",
            Self::GplvmIsomap => "gplvm-isomap",
            Self::Sgplvm => "sgplvm",
        }
    }
}

/// Any reducer a model can hold.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyReducer {
    Pca(PcaReducer),
    Isomap(Isomap),
    Lle(Lle),
    Gplvm(Box<Gplvm>),
}

impl AnyReducer {
    pub fn kind(&self) -> ReducerKind {
        match self {
            Self::Pca(_) => ReducerKind::Pca,
            Self::Isomap(_) => ReducerKind::Isomap,
            Self::Lle(_) => ReducerKind::Lle,
            Self::Gplvm(g) => g.kind(),
        }
    }

    fn inner(&self) -> &dyn Reducer {
        match self {
            Self::Pca(r) => r,
            Self::Isomap(r) => r,
            Self::Lle(r) => r,
            Self::Gplvm(r) => r.as_ref(),
        }
    }

    fn inner_mut(&mut self) -> &mut dyn Reducer {
        match self {
            Self::Pca(r) => r,
            Self::Isomap(r) => r,
            Self::Lle(r) => r,
            Self::Gplvm(r) => r.as_mut(),
        }
    }
}

impl Reducer for AnyReducer {
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError> {
        self.inner_mut().fit(y)
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        self.inner().transform(y)
    }

    fn dim(&self) -> usize {
        self.inner().dim()
    }

    fn inputs_used(&self) -> Option<usize> {
        self.inner().inputs_used()
    }
}
