//! The simulated scene: which preset, sensor noise, brightness drift, light
//! steps, lighting and static obstacles.

use serde::Deserialize;

use super::validate::{Violation, fail};

/// `sim.scene`: what the simulated cameras look at.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ScenePreset {
    /// The report's setup: dark matte walls and floor, a light arm, one
    /// diffuse light, no cast shadows, gray (neutral colour) frames.
    #[default]
    Studio,
    /// A cluttered colour lab: textured coloured walls and clutter (much of
    /// it at the arm's gray level in another hue, some of the arm's own
    /// colour), a point light casting the arm's shadow on floor and walls,
    /// anti-aliased edges, colour sensor noise.
    Lab,
}

/// `[sim]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// The scene preset.
    #[serde(default)]
    pub scene: ScenePreset,
    /// Frame rate of simulated cameras and trajectories.
    pub fps: f64,
    /// Standard deviation of per-pixel Gaussian sensor noise, in grey levels (of 255).
    pub noise_sigma: f64,
    /// Relative amplitude of the slow global brightness drift (0 = off).
    pub drift_amplitude: f64,
    /// Period of the drift in seconds.
    pub drift_period_s: f64,
    /// Relative change of the light level at each light step (0 = off):
    /// the light is switched between 1 and 1 + this every
    /// `light_step_period_s`, over `light_step_ramp_s`.
    #[serde(default)]
    pub light_step: f64,
    #[serde(default = "light_step_period_s")]
    pub light_step_period_s: f64,
    #[serde(default = "light_step_ramp_s")]
    pub light_step_ramp_s: f64,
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

fn light_step_period_s() -> f64 {
    30.0
}

fn light_step_ramp_s() -> f64 {
    0.5
}

impl SimConfig {
    /// The light-step keys beyond their seconds limits (the rest of `[sim]`
    /// is checked with the config).
    pub(super) fn validate_light_step(&self) -> Result<(), Violation> {
        if !(0.0..=1.0).contains(&self.light_step) {
            return fail(
                "sim.light_step",
                format!("must be within 0..1, got {}", self.light_step),
            );
        }
        if !(self.light_step_ramp_s > 0.0 && self.light_step_ramp_s < self.light_step_period_s) {
            return fail(
                "sim.light_step_ramp_s",
                format!(
                    "must be positive and below sim.light_step_period_s, got {}",
                    self.light_step_ramp_s
                ),
            );
        }
        Ok(())
    }

    /// Light level at `t_s`: 1 or 1 + `light_step`, switched every
    /// `light_step_period_s` (first up, then down) along a linear ramp of
    /// `light_step_ramp_s`.
    pub fn light_level(&self, t_s: f64) -> f64 {
        if self.light_step == 0.0 {
            return 1.0;
        }
        let period = self.light_step_period_s;
        let k = (t_s / period).floor();
        let into = t_s - k * period;
        let ramp = (into / self.light_step_ramp_s).min(1.0);
        // Steps k = 0, 1, 2, ... end up at levels on, off, on, ...; the
        // first period starts off (the background plates' level).
        let (from, to) = if k < 1.0 {
            (1.0, 1.0)
        } else if (k as i64) % 2 == 1 {
            (1.0, 1.0 + self.light_step)
        } else {
            (1.0 + self.light_step, 1.0)
        };
        from + (to - from) * ramp
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Config;

    #[test]
    fn the_light_steps_up_and_down_within_its_ramp() {
        let mut s = Config::embedded().unwrap().sim;
        s.light_step = 0.3;
        s.light_step_period_s = 10.0;
        s.light_step_ramp_s = 0.5;
        assert_eq!(s.light_level(5.0), 1.0);
        assert_eq!(s.light_level(10.0), 1.0);
        assert!((s.light_level(10.25) - 1.15).abs() < 1e-9);
        assert!((s.light_level(12.0) - 1.3).abs() < 1e-9);
        assert!((s.light_level(20.5) - 1.0).abs() < 1e-9);
        s.light_step = 0.0;
        assert_eq!(s.light_level(12.0), 1.0);
    }
}
