//! What can be wrong with a recording, each naming the file (and, for a
//! damaged file, the byte offset where reading stopped).

use std::path::PathBuf;

use visroad_camera::FrameError;

use crate::dataset::DatasetError;
use crate::vision::VisionError;

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: writing MCAP: {error}")]
    Write {
        path: PathBuf,
        error: mcap::McapError,
    },
    /// The file is cut off or damaged; everything before `offset` was read.
    #[error(
        "{path}: {what} at byte {offset} of {len} ({message}); the {messages} messages before it are readable"
    )]
    Damaged {
        path: PathBuf,
        what: &'static str,
        offset: u64,
        len: u64,
        messages: u64,
        message: String,
    },
    /// A record that reads but does not hold what visroad expects.
    #[error("{path}: {message}")]
    Content { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Usage { path: PathBuf, message: String },
}

/// A conversion between a recording and an image-folder dataset that failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error("{path}: {error}")]
    Frame { path: PathBuf, error: FrameError },
    #[error("{path}: {error}")]
    Vision { path: PathBuf, error: VisionError },
}

impl RecordError {
    /// Whether reading stopped at damage (truncation or corruption).
    pub fn is_damage(&self) -> bool {
        matches!(self, Self::Damaged { .. })
    }
}
