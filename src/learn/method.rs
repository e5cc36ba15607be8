//! The interface `eval` compares methods through: fitted on training inputs
//! (PCA-basis coordinates) and angles, applied to one input at a time in two
//! timed steps, `transform` (input → latent) and `predict_latent` (latent →
//! angles ± σ). Reducer + GP pipelines are methods; so is the kNN baseline,
//! and so is the shared GPLVM, which predicts angles itself. A model file
//! holds an [`AnyMethod`].

use super::error::LearnError;
use super::gp::{Gp, GpFitReport, GpSettings, Prediction};
use super::gplvm::shared::Sgplvm;
use super::points::Points;
use super::reducer::{AnyReducer, Reducer};

/// A way of estimating joint angles from basis coordinates.
pub trait Method {
    /// The name `eval` reports (`knn`, `pca`, `isomap`, …).
    fn name(&self) -> String;
    /// Fits on training inputs `y` (N × basis dims) and angles (N × joints, degrees).
    fn fit(&mut self, y: &Points, angles: &Points) -> Result<(), LearnError>;
    /// The latent representation of one input (the out-of-sample mapping).
    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError>;
    /// Angles ± σ (degrees) from a latent point.
    fn predict_latent(&self, x: &[f64]) -> Result<Prediction, LearnError>;
    /// How many leading basis coordinates `transform` reads (`None`: all).
    fn inputs_used(&self) -> Option<usize> {
        None
    }
    /// Both steps.
    fn predict(&self, y: &[f64]) -> Result<Prediction, LearnError> {
        self.predict_latent(&self.transform(y)?)
    }
    /// The latent points of the training inputs from the last fit (in
    /// training order), for methods that have a latent space.
    fn training_latent(&self) -> Option<&Points> {
        None
    }
}

/// A reducer followed by GP regression on its embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Pipeline {
    pub reducer: AnyReducer,
    pub gp: Option<Gp>,
    pub settings: GpSettings,
    /// What the last fit did (not stored in model files).
    pub report: Option<GpFitReport>,
    /// The reducer's training embedding from the last fit (not stored in model files).
    pub embedding: Option<Points>,
}

impl Pipeline {
    /// An unfitted pipeline.
    pub fn new(reducer: AnyReducer, settings: GpSettings) -> Self {
        Self {
            reducer,
            gp: None,
            settings,
            report: None,
            embedding: None,
        }
    }

    fn gp(&self) -> Result<&Gp, LearnError> {
        self.gp.as_ref().ok_or_else(|| {
            LearnError::Invalid(format!(
                "the {} pipeline is used before it was fitted",
                self.name()
            ))
        })
    }
}

impl Method for Pipeline {
    fn name(&self) -> String {
        self.reducer.kind().name().into()
    }

    fn fit(&mut self, y: &Points, angles: &Points) -> Result<(), LearnError> {
        let x = self.reducer.fit(y)?;
        let (gp, report) = Gp::fit(&x, angles, &self.settings)?;
        self.gp = Some(gp);
        self.report = Some(report);
        self.embedding = Some(x);
        Ok(())
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        self.reducer.transform(y)
    }

    fn predict_latent(&self, x: &[f64]) -> Result<Prediction, LearnError> {
        self.gp()?.predict(x)
    }

    fn inputs_used(&self) -> Option<usize> {
        self.reducer.inputs_used()
    }

    fn training_latent(&self) -> Option<&Points> {
        self.embedding.as_ref()
    }
}

/// A method a model file can hold.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyMethod {
    Pipeline(Pipeline),
    Shared(Sgplvm),
}

impl AnyMethod {
    fn inner(&self) -> &dyn Method {
        match self {
            Self::Pipeline(p) => p,
            Self::Shared(s) => s,
        }
    }
}

impl Method for AnyMethod {
    fn name(&self) -> String {
        self.inner().name()
    }

    fn fit(&mut self, y: &Points, angles: &Points) -> Result<(), LearnError> {
        match self {
            Self::Pipeline(p) => p.fit(y, angles),
            Self::Shared(s) => s.fit(y, angles),
        }
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        self.inner().transform(y)
    }

    fn predict_latent(&self, x: &[f64]) -> Result<Prediction, LearnError> {
        self.inner().predict_latent(x)
    }

    fn training_latent(&self) -> Option<&Points> {
        self.inner().training_latent()
    }

    fn inputs_used(&self) -> Option<usize> {
        self.inner().inputs_used()
    }
}
