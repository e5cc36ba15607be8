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
    /// How uncompressed frames are stored.
    pub images: RecordImages,
    /// JPEG quality (1..=100) when `images = "jpeg"`.
    pub jpeg_quality: u8,
}

/// How a recording stores frames that arrive uncompressed (MJPEG frames are
/// always kept as they came).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordImages {
    /// `foxglove.RawImage`: every pixel as captured (~18 MB/s for two 640x480 YUYV streams).
    Raw,
    /// `foxglove.CompressedImage` JPEG at `jpeg_quality`: lossy, a fraction of the size.
    Jpeg,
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
        if !(1..=100).contains(&self.jpeg_quality) {
            return Err(Violation {
                key: "record.jpeg_quality".into(),
                message: format!("must be within 1..=100, got {}", self.jpeg_quality),
            });
        }
        rate_within("record.joints_hz", self.joints_hz, seconds::POLL_RATE)
    }
}
