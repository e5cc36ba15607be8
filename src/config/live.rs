//! `[live]`: the daemon's live view, a Foxglove WebSocket server.

use serde::Deserialize;

use super::seconds;
use super::validate::{Violation, count_within, fail, rate_within};

/// `[live]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiveConfig {
    /// `host:port` to listen on; empty: no live view. Anyone who can reach
    /// the address can watch (nobody can command), so keep it local.
    pub address: String,
    /// Camera images and silhouettes sent per second at most.
    pub image_hz: f64,
    /// Images are downscaled by this factor (1: full size) before JPEG.
    pub image_scale: u32,
    /// JPEG quality (1..=100) of the camera images.
    pub jpeg_quality: u8,
}

impl LiveConfig {
    /// Whether the daemon serves the live view.
    pub fn enabled(&self) -> bool {
        !self.address.is_empty()
    }

    pub(super) fn validate(&self) -> Result<(), Violation> {
        if self.enabled() && !self.address.contains(':') {
            return fail(
                "live.address",
                format!(
                    "must be host:port such as 127.0.0.1:8765 (or empty for no live view), got `{}`",
                    self.address
                ),
            );
        }
        count_within("live.image_scale", self.image_scale as usize, 1..=16)?;
        count_within("live.jpeg_quality", self.jpeg_quality as usize, 1..=100)?;
        rate_within("live.image_hz", self.image_hz, seconds::POLL_RATE)
    }
}
