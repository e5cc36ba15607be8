//! The simulated scene: sensor noise, brightness drift, lighting and static
//! obstacles.

use serde::Deserialize;

/// `[sim]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Frame rate of simulated cameras and trajectories.
    pub fps: f64,
    /// Standard deviation of per-pixel Gaussian sensor noise, in grey levels (of 255).
    pub noise_sigma: f64,
    /// Relative amplitude of the slow global brightness drift (0 = off).
    pub drift_amplitude: f64,
    /// Period of the drift in seconds.
    pub drift_period_s: f64,
    /// Direction towards the light (world, need not be unit length).
    pub light_dir: [f64; 3],
    /// Grey level (0..255) of the arm's paint under full light.
    pub arm_albedo: f64,
    /// Ambient share of the lighting, 0..1.
    pub ambient: f64,
    /// Static boxes in the scene, rendered in both views.
    #[serde(default)]
    pub obstacles: Vec<BoxObstacle>,
}

/// `[[sim.obstacles]]`: an axis-aligned box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
    /// Grey level of the box's faces under full light.
    pub albedo: f64,
}

impl BoxObstacle {
    /// The box as the collision checks see it.
    pub fn aabb(&self) -> crate::kinematics::collision::Aabb {
        crate::kinematics::collision::Aabb {
            min_m: self.min_m,
            max_m: self.max_m,
        }
    }
}
