//! Failures of the learning code: numerical (a matrix that cannot be
//! factorised), structural (a disconnected neighbourhood graph) and input
//! shape errors. Model-file errors are in [`super::model::ModelError`].

/// A failure while fitting or applying a learned mapping.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error(
        "{what}: the matrix is not positive definite even after adding jitter {jitter:.1e} to its diagonal"
    )]
    NotPositiveDefinite { what: String, jitter: f64 },
    #[error(
        "the {k}-nearest-neighbour graph of the training features is disconnected ({components} components); \
         geodesic distances need one component: use more neighbours (e.g. {suggest})"
    )]
    Disconnected {
        k: usize,
        components: usize,
        suggest: usize,
    },
    #[error("{what}: the eigen/singular value decomposition did not converge")]
    Decomposition { what: String },
    #[error("{what}: expected {expected}-dimensional input, got {got}")]
    Dimension {
        what: String,
        expected: usize,
        got: usize,
    },
    #[error("{what}: needs at least {need} training samples, got {got}")]
    TooFew {
        what: String,
        need: usize,
        got: usize,
    },
    #[error("{0}")]
    Invalid(String),
}

/// Checks that `got == expected` for input `what`.
pub fn check_dim(what: &str, expected: usize, got: usize) -> Result<(), LearnError> {
    if expected == got {
        Ok(())
    } else {
        Err(LearnError::Dimension {
            what: what.into(),
            expected,
            got,
        })
    }
}
