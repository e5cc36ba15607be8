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
}
