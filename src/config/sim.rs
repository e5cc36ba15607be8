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
    /// Time windows in which a live simulated camera is disturbed (shifted
    /// or covered), to test how the daemon reacts.
    #[serde(default)]
    pub disturb: Vec<Disturbance>,
}

/// What happens to a disturbed simulated camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DisturbanceKind {
    /// The picture moves `px` pixels sideways (a knocked camera).
    Shift,
    /// A dark, noisy frame (a hand over the lens).
    Cover,
}

/// `sim.disturb = [{ camera, kind, from_s, to_s, px }]`: camera `camera`
/// is disturbed from `from_s` to `to_s` (seconds since it started, by the
/// wall clock: a busy machine renders fewer frames, not later knocks).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub camera: usize,
    pub kind: DisturbanceKind,
    pub from_s: f64,
    pub to_s: f64,
    /// Pixels to the right (negative: left); `shift` only.
    #[serde(default)]
    pub px: i32,
}

/// The largest shift `sim.disturb` takes: "a few pixels", not a new view.
pub const MAX_SHIFT_PX: i32 = 64;

impl Disturbance {
    /// Whether camera `cam` is disturbed by this at `t_s`.
    pub fn covers(&self, cam: usize, t_s: f64) -> bool {
        self.camera == cam && (self.from_s..self.to_s).contains(&t_s)
    }
}

/// `[[sim.obstacles]]`: an axis-aligned box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
    /// Grey level of the box's faces under full light.
    pub albedo: f64,
    /// The box enters the scene this many seconds after the simulated
    /// cameras started (by frame count, frame / `sim.fps`), as if dropped
    /// there; absent: it is there from the start.
    #[serde(default)]
    pub appear_s: Option<f64>,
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

    /// `sim.disturb`: each window's camera, times and shift.
    pub(super) fn validate_disturb(&self) -> Result<(), Violation> {
        for (k, d) in self.disturb.iter().enumerate() {
            let key = |field: &str| format!("sim.disturb[{k}].{field}");
            if d.camera > 1 {
                return fail(key("camera"), format!("must be 0 or 1, got {}", d.camera));
            }
            if !(d.from_s.is_finite() && d.from_s >= 0.0) {
                return fail(
                    key("from_s"),
                    format!("must be a time of 0 s or later, got {}", d.from_s),
                );
            }
            if !(d.to_s.is_finite() && d.to_s > d.from_s) {
                return fail(
                    key("to_s"),
                    format!("must be after from_s = {}, got {}", d.from_s, d.to_s),
                );
            }
            match d.kind {
                DisturbanceKind::Shift if d.px == 0 || d.px.abs() > MAX_SHIFT_PX => {
                    return fail(
                        key("px"),
                        format!(
                            "a shift must move 1 to {MAX_SHIFT_PX} pixels either way, got {}",
                            d.px
                        ),
                    );
                }
                DisturbanceKind::Cover if d.px != 0 => {
                    return fail(key("px"), "only a shift takes px; a cover has none");
                }
                _ => {}
            }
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

    /// The embedded configuration with `disturb = ...` in `[sim]`.
    fn with_disturb(list: &str) -> Result<Config, String> {
        let text =
            crate::config::DEFAULT_TOML.replace("[sim]\n", &format!("[sim]\ndisturb = {list}\n"));
        Config::from_toml(&text, crate::config::ConfigSource::Embedded).map_err(|e| e.to_string())
    }

    #[test]
    fn disturbances_are_read_and_checked_naming_the_key() {
        let cfg = with_disturb(
            r#"[{ camera = 0, kind = "shift", from_s = 2.0, to_s = 5.0, px = 6 }, { camera = 1, kind = "cover", from_s = 1.0, to_s = 1.5 }]"#,
        )
        .unwrap();
        let d = &cfg.sim.disturb;
        assert_eq!(d.len(), 2);
        assert!(d[0].covers(0, 2.0) && d[0].covers(0, 4.9));
        assert!(!d[0].covers(0, 5.0) && !d[0].covers(1, 3.0) && !d[0].covers(0, 1.9));
        assert_eq!(d[1].kind, super::DisturbanceKind::Cover);
        for (list, key, says) in [
            (
                r#"[{ camera = 2, kind = "cover", from_s = 1.0, to_s = 2.0 }]"#,
                "sim.disturb[0].camera",
                "0 or 1",
            ),
            (
                r#"[{ camera = 0, kind = "cover", from_s = 1.0, to_s = 2.0 }, { camera = 0, kind = "cover", from_s = 3.0, to_s = 3.0 }]"#,
                "sim.disturb[1].to_s",
                "after from_s",
            ),
            (
                r#"[{ camera = 0, kind = "shift", from_s = 1.0, to_s = 2.0 }]"#,
                "sim.disturb[0].px",
                "1 to 64",
            ),
            (
                r#"[{ camera = 0, kind = "cover", from_s = 1.0, to_s = 2.0, px = 3 }]"#,
                "sim.disturb[0].px",
                "only a shift",
            ),
            (
                r#"[{ camera = 0, kind = "shift", from_s = -1.0, to_s = 2.0, px = 3 }]"#,
                "sim.disturb[0].from_s",
                "0 s or later",
            ),
        ] {
            let e = with_disturb(list).unwrap_err();
            assert!(e.contains(key) && e.contains(says), "{list}: {e}");
        }
        let e = with_disturb(r#"[{ camera = 0, kind = "tilt", from_s = 1.0, to_s = 2.0 }]"#)
            .unwrap_err();
        assert!(e.contains("tilt"), "{e}");
    }
}
