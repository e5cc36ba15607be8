//! How `visroad dataset synth` moves the simulated arm.

use serde::Deserialize;

/// `[dataset]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetConfig {
    /// Frames per commanded configuration in `sequence` mode (the report:
    /// 4320 frames of 135 configurations = 32).
    pub frames_per_configuration: u32,
    /// Cruise speed of each joint as a fraction of its maximum speed.
    pub speed_fraction: f64,
    /// Acceleration of each joint as a fraction of its maximum acceleration.
    pub accel_fraction: f64,
    /// Time the arm holds still at each target, in seconds.
    pub dwell_s: f64,
    /// How `sequence` mode picks each next target.
    #[serde(default)]
    pub tour: Tour,
    /// `cover` tour: reachable targets drawn per segment, of which the one
    /// whose frames lie farthest from the frames so far is taken.
    #[serde(default = "default_cover_candidates")]
    pub cover_candidates: u32,
    /// `cover` tour: a frame's distance to the frames so far counts up to
    /// this many degrees (beyond it, every empty region is as good).
    #[serde(default = "default_cover_radius_deg")]
    pub cover_radius_deg: f64,
}

/// `dataset.tour`
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tour {
    /// Each target steered into the learned volume's least-visited parts.
    #[default]
    Cover,
    /// Each target uniform at random (the datasets before `cover`).
    Random,
}

fn default_cover_candidates() -> u32 {
    32
}

fn default_cover_radius_deg() -> f64 {
    30.0
}
