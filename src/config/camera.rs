//! Camera entries of the configuration: the device, pose and intrinsics of
//! each view.

use serde::Deserialize;

/// `[[cameras]]`: a pinhole camera looking at the arm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    pub name: String,
    /// V4L2 device; prefer a stable `/dev/v4l/by-id/...-video-index0` name.
    pub device: String,
    /// Optical centre in world coordinates (metres; z up, arm base at the origin).
    pub position_m: [f64; 3],
    /// A world point on the optical axis.
    pub look_at_m: [f64; 3],
    /// Focal length in pixels.
    pub focal_px: f64,
    pub width: u32,
    pub height: u32,
}
