//! The error that says the user asked for something that cannot be done,
//! for checks that have no typed error of their own: the command line maps
//! it (anywhere in an error's chain) to exit code 2.

/// An error in what the user asked for (arguments that parse but make no sense).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);
