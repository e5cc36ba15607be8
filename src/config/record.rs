//! How recordings (MCAP files) are written.

use serde::Deserialize;

use super::seconds;
use super::validate::{Violation, rate_within};

/// Chunk compression of recordings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordCompression {
    /// Fast enough for two raw 640x480 streams on one core.
    Lz4,
    None,
}

/// `[record]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    pub compression: RecordCompression,
    /// Uncompressed size at which a chunk is closed and written; a crash
    /// loses at most the chunk being filled.
    pub chunk_size_kib: u64,
    /// How often `visroad record` reads the controller's `W2` for
    /// `/joints` while the arm holds still or is moved by hand.
    pub joints_hz: f64,
}

impl RecordConfig {
    pub(super) fn validate(&self) -> Result<(), Violation> {
        if !(64..=1_048_576).contains(&self.chunk_size_kib) {
            return Err(Violation {
                key: "record.chunk_size_kib".into(),
                message: format!(
                    "must be within 64..1048576 KiB, got {}",
                    self.chunk_size_kib
                ),
            });
        }
        rate_within("record.joints_hz", self.joints_hz, seconds::POLL_RATE)
    }
}
