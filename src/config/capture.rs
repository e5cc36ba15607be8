//! How real cameras are captured and their frames paired.

use std::time::Duration;

use serde::Deserialize;
use visroad_camera::PixelFormat;
use visroad_camera::v4l2::CaptureSpec;

use super::CameraConfig;
use super::seconds;
use super::validate::{Violation, count_within, rate_within};

/// Pixel formats a V4L2 camera is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CaptureFormat {
    /// YUYV 4:2:2, 2 bytes per pixel: exact, but 18.4 MB/s per camera at 640x480x30.
    Yuyv,
    /// Motion-JPEG: far less USB bandwidth, so two cameras fit on one bus.
    Mjpeg,
}

/// `[capture]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureConfig {
    pub pixel_format: CaptureFormat,
    /// Frame rate asked of the cameras.
    pub fps: f64,
    /// MMAP buffers per camera.
    pub buffers: u32,
    /// A camera that delivers no frame for this long is reopened.
    pub timeout_ms: u64,
    /// Reopen attempts before a stalled camera is an error.
    pub reopen_attempts: u32,
    /// Frames of the two cameras pair when closer than this; default half a frame period.
    #[serde(default)]
    pub pair_tolerance_ms: Option<f64>,
}

impl CaptureConfig {
    /// What to ask camera `cam` for.
    pub fn spec(&self, cam: &CameraConfig) -> CaptureSpec {
        CaptureSpec {
            width: cam.width,
            height: cam.height,
            format: match self.pixel_format {
                CaptureFormat::Yuyv => PixelFormat::Yuyv,
                CaptureFormat::Mjpeg => PixelFormat::Mjpeg,
            },
            fps: self.fps,
            buffers: self.buffers,
            timeout: Duration::from_millis(self.timeout_ms),
            reopen_attempts: self.reopen_attempts,
        }
    }

    /// The pairing tolerance for sources running at `fps`, in nanoseconds.
    pub fn pair_tolerance_ns(&self, fps: f64) -> u64 {
        match self.pair_tolerance_ms {
            Some(ms) => (ms * 1e6).round() as u64,
            None => visroad_camera::pairing::default_tolerance_ns(fps),
        }
    }

    pub(super) fn validate(&self) -> Result<(), Violation> {
        let fail = |key: &str, message: String| {
            Err(Violation {
                key: format!("capture.{key}"),
                message,
            })
        };
        rate_within("capture.fps", self.fps, seconds::FRAME_RATE)?;
        if !(2..=32).contains(&self.buffers) {
            return fail(
                "buffers",
                format!("must be within 2..32, got {}", self.buffers),
            );
        }
        count_within(
            "capture.reopen_attempts",
            self.reopen_attempts as usize,
            0..=100,
        )?;
        if !(50..=60_000).contains(&self.timeout_ms) {
            return fail(
                "timeout_ms",
                format!("must be within 50..60000 ms, got {}", self.timeout_ms),
            );
        }
        if let Some(ms) = self.pair_tolerance_ms {
            let period_ms = 1000.0 / self.fps;
            if !(ms > 0.0 && ms <= period_ms) {
                return fail(
                    "pair_tolerance_ms",
                    format!("must be within (0, {period_ms:.1}] ms (one frame period), got {ms}"),
                );
            }
        }
        Ok(())
    }
}
