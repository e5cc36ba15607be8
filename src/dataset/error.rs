//! What can be wrong with a dataset folder, each naming the file (and row).

use std::path::PathBuf;

use crate::imageio::ImageError;

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Csv {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: missing ({what})")]
    Missing { path: PathBuf, what: String },
    #[error(
        "{path}: frame is {actual_w}x{actual_h}, but the config expects {expected_w}x{expected_h}"
    )]
    Size {
        path: PathBuf,
        expected_w: u32,
        expected_h: u32,
        actual_w: u32,
        actual_h: u32,
    },
    #[error("{path}: {message}")]
    Mismatch { path: PathBuf, message: String },
    #[error(transparent)]
    Image(#[from] ImageError),
}
