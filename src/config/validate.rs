//! Whole-configuration checks that serde cannot express: ranges, orderings,
//! indices and sizes. Each failure names the key it is about.

// `!(x > y)` is meant: it also refuses NaN, which `x <= y` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::Config;
use super::seconds::{self, RateLimit, SecondsLimit};

/// One failed check: the dotted key and what was expected.
#[derive(Debug)]
pub struct Violation {
    pub key: String,
    pub message: String,
}

pub(super) fn fail<T>(key: impl Into<String>, message: impl Into<String>) -> Result<T, Violation> {
    Err(Violation {
        key: key.into(),
        message: message.into(),
    })
}

pub(super) fn positive(key: &str, v: f64) -> Result<(), Violation> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(key, format!("must be a positive number, got {v}"))
    }
}

/// A seconds value within `limit`.
pub(super) fn seconds_within(key: &str, v: f64, limit: SecondsLimit) -> Result<(), Violation> {
    limit.check(v).map(drop).or_else(|m| fail(key, m))
}

/// A rate within `limit`.
pub(super) fn rate_within(key: &str, hz: f64, limit: RateLimit) -> Result<(), Violation> {
    limit.period(hz).map(drop).or_else(|m| fail(key, m))
}

/// A millisecond timeout: at least 1 ms, at most [`seconds::MAX_MS`].
pub(super) fn millis(key: &str, v: u64) -> Result<(), Violation> {
    if (1..=seconds::MAX_MS).contains(&v) {
        Ok(())
    } else {
        fail(
            key,
            format!("must be within 1..={} ms, got {v}", seconds::MAX_MS),
        )
    }
}

/// A count within `range`: counts that size work or memory have an upper bound.
pub(super) fn count_within(
    key: &str,
    v: usize,
    range: std::ops::RangeInclusive<usize>,
) -> Result<(), Violation> {
    if range.contains(&v) {
        Ok(())
    } else {
        fail(
            key,
            format!(
                "must be within {}..={}, got {v}",
                range.start(),
                range.end()
            ),
        )
    }
}

/// A number within the closed range `[lo, hi]` (NaN refused), `unit` after the bound.
pub(super) fn number_within(
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), Violation> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        fail(key, format!("must be within {lo}..={hi}{unit}, got {v}"))
    }
}

fn ordered_range(key: &str, r: [f64; 2]) -> Result<(), Violation> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return fail(key, format!("must be finite, got {r:?}"));
    }
    if r[0] > r[1] {
        return fail(key, format!("min {} is greater than max {}", r[0], r[1]));
    }
    Ok(())
}

impl Config {
    pub(super) fn validate(&self) -> Result<(), Violation> {
        // Seconds first: the checks below compare some of them.
        for (key, v, limit) in self.seconds_keys() {
            seconds_within(key, v, limit)?;
        }
        self.validate_arm()?;
        self.validate_cameras()?;
        self.validate_sim()?;
        self.validate_dataset()?;
        self.vision.validate(&self.cameras[0])?;
        self.learn.validate()?;
        self.validate_daemon()?;
        self.plan.validate(self.n_learned())?;
        self.capture.validate()?;
        self.record.validate()?;
        self.live.validate()?;
        self.ros2.validate()?;
        if self.serial.baud == 0 {
            return fail("serial.baud", "must be a positive baud rate such as 38400");
        }
        if !matches!(self.serial.stop_bits, 1 | 2) {
            return fail(
                "serial.stop_bits",
                format!("must be 1 or 2, got {}", self.serial.stop_bits),
            );
        }
        millis("serial.write_timeout_ms", self.serial.write_timeout_ms)?;
        let limits: Vec<[f64; 2]> = self.arm.joints.iter().map(|j| j.limits_deg).collect();
        self.crs.validate(&limits)
    }

    /// Every key that gives seconds, with its limit. A test checks that no
    /// `*_s` key of the embedded configuration is missing here.
    pub(super) fn seconds_keys(&self) -> [(&'static str, f64, SecondsLimit); 19] {
        let (c, d) = (&self.crs, &self.daemon);
        [
            (
                "crs.home_timeout_s",
                c.home_timeout_s,
                seconds::CONTROLLER_TIMEOUT,
            ),
            (
                "crs.deadline_slack_s",
                c.deadline_slack_s,
                seconds::DEADLINE_SLACK,
            ),
            (
                "crs.deadline_cap_s",
                c.deadline_cap_s,
                seconds::CONTROLLER_TIMEOUT,
            ),
            (
                "crs.sim.silent_after_s",
                c.sim.silent_after_s,
                seconds::SIM_FAULT,
            ),
            ("daemon.divergence_s", d.divergence_s, seconds::SUPERVISION),
            (
                "daemon.estimate_stale_s",
                d.estimate_stale_s,
                seconds::SUPERVISION,
            ),
            (
                "daemon.position_fresh_s",
                d.position_fresh_s,
                seconds::SUPERVISION,
            ),
            (
                "daemon.heartbeat_max_age_s",
                d.heartbeat_max_age_s,
                seconds::SUPERVISION,
            ),
            (
                "daemon.position_poll_s",
                d.position_poll_s,
                seconds::SUPERVISION,
            ),
            (
                "daemon.reconnect_backoff_s",
                d.reconnect_backoff_s,
                seconds::SUPERVISION,
            ),
            (
                "daemon.reconnect_backoff_max_s",
                d.reconnect_backoff_max_s,
                seconds::SUPERVISION,
            ),
            ("daemon.fault_exit_s", d.fault_exit_s, seconds::SUPERVISION),
            (
                "daemon.obstacle_persist_s",
                d.obstacle_persist_s,
                seconds::OBSTACLE,
            ),
            (
                "daemon.obstacle_keep_s",
                d.obstacle_keep_s,
                seconds::OBSTACLE,
            ),
            ("dataset.dwell_s", self.dataset.dwell_s, seconds::DWELL),
            (
                "sim.drift_period_s",
                self.sim.drift_period_s,
                seconds::DRIFT_PERIOD,
            ),
            (
                "sim.light_step_period_s",
                self.sim.light_step_period_s,
                seconds::LIGHT_STEP,
            ),
            (
                "sim.light_step_ramp_s",
                self.sim.light_step_ramp_s,
                seconds::LIGHT_STEP,
            ),
            (
                "vision.health.hold_s",
                self.vision.health.hold_s,
                seconds::VIEW_HOLD,
            ),
        ]
    }

    fn validate_daemon(&self) -> Result<(), Violation> {
        let d = &self.daemon;
        let p = &d.ipc_prefix;
        if p.is_empty()
            || p.len() > 64
            || !p
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            return fail(
                "daemon.ipc_prefix",
                format!("`{p}`: expected 1 to 64 letters, digits, `_` or `-`"),
            );
        }
        positive("daemon.max_goal_sigma_deg", d.max_goal_sigma_deg)?;
        if !(1..=256).contains(&d.goal_neighbours) {
            return fail(
                "daemon.goal_neighbours",
                format!("must be within 1..=256, got {}", d.goal_neighbours),
            );
        }
        positive("daemon.max_goal_spread_deg", d.max_goal_spread_deg)?;
        positive("daemon.max_goal_novelty", d.max_goal_novelty)?;
        positive("daemon.divergence_deg", d.divergence_deg)?;
        positive("daemon.obstacle_arm_radius_deg", d.obstacle_arm_radius_deg)?;
        if !(1..=64).contains(&d.obstacle_arm_nodes) {
            return fail(
                "daemon.obstacle_arm_nodes",
                format!("must be within 1..=64, got {}", d.obstacle_arm_nodes),
            );
        }
        if d.obstacle_arm_margin_cells > 64 {
            return fail(
                "daemon.obstacle_arm_margin_cells",
                format!("must be at most 64, got {}", d.obstacle_arm_margin_cells),
            );
        }
        if !(1..=36_300).contains(&d.obstacle_min_cells) {
            return fail(
                "daemon.obstacle_min_cells",
                format!("must be within 1..=36300, got {}", d.obstacle_min_cells),
            );
        }
        Ok(())
    }

    fn validate_arm(&self) -> Result<(), Violation> {
        let arm = &self.arm;
        let n = arm.joints.len();
        if n == 0 || n > crate::kinematics::MAX_JOINTS {
            return fail(
                "arm.joints",
                format!(
                    "expected 1 to {} joints, got {n}",
                    crate::kinematics::MAX_JOINTS
                ),
            );
        }
        if n < 5 {
            return fail(
                "arm.joints",
                format!(
                    "the simulated arm needs at least 5 joints (waist to wrist pitch), got {n}"
                ),
            );
        }
        if arm.learned.is_empty() {
            return fail("arm.learned", "expected at least one learned joint index");
        }
        for (k, &idx) in arm.learned.iter().enumerate() {
            if idx >= n {
                return fail(
                    "arm.learned",
                    format!(
                        "learned joint index {idx} is out of range: the arm has joints 0..{}",
                        n - 1
                    ),
                );
            }
            if arm.learned[..k].contains(&idx) {
                return fail("arm.learned", format!("joint index {idx} is listed twice"));
            }
        }
        for (i, j) in arm.joints.iter().enumerate() {
            let key = |k: &str| format!("arm.joints[{i}].{k}");
            ordered_range(&key("limits_deg"), j.limits_deg)?;
            if let Some(r) = j.learn_range_deg {
                ordered_range(&key("learn_range_deg"), r)?;
                if r[0] < j.limits_deg[0] || r[1] > j.limits_deg[1] {
                    return fail(
                        key("learn_range_deg"),
                        format!("{r:?} must lie inside limits_deg {:?}", j.limits_deg),
                    );
                }
            }
            positive(&key("max_speed_deg_s"), j.max_speed_deg_s)?;
            positive(&key("max_accel_deg_s2"), j.max_accel_deg_s2)?;
            if !(j.fixed_deg >= j.limits_deg[0] && j.fixed_deg <= j.limits_deg[1]) {
                return fail(
                    key("fixed_deg"),
                    format!(
                        "{} must lie inside limits_deg {:?}",
                        j.fixed_deg, j.limits_deg
                    ),
                );
            }
        }
        let l = &arm.links;
        for (name, v) in [
            ("base_m", l.base_m),
            ("upper_arm_m", l.upper_arm_m),
            ("forearm_m", l.forearm_m),
            ("tool_m", l.tool_m),
        ] {
            positive(&format!("arm.links.{name}"), v)?;
        }
        for r in arm.radii_m {
            positive("arm.radii_m", r)?;
        }
        Ok(())
    }

    fn validate_cameras(&self) -> Result<(), Violation> {
        if self.cameras.len() != 2 {
            return fail(
                "cameras",
                format!(
                    "expected exactly 2 [[cameras]] entries, got {}",
                    self.cameras.len()
                ),
            );
        }
        for (i, c) in self.cameras.iter().enumerate() {
            let key = |k: &str| format!("cameras[{i}].{k}");
            if c.device.trim().is_empty() {
                return fail(
                    key("device"),
                    "must name a V4L2 device such as /dev/v4l/by-id/...",
                );
            }
            positive(&key("focal_px"), c.focal_px)?;
            if c.width < 16 || c.height < 16 || c.width > 8192 || c.height > 8192 {
                return fail(
                    key("width"),
                    format!(
                        "frame size {}x{} must be within 16..8192 per side",
                        c.width, c.height
                    ),
                );
            }
            let axis: Vec<f64> = (0..3).map(|k| c.look_at_m[k] - c.position_m[k]).collect();
            let len = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            if len.is_nan() || len <= 1e-6 {
                return fail(key("look_at_m"), "must differ from position_m");
            }
            if (axis[0] * axis[0] + axis[1] * axis[1]).sqrt() < 1e-6 * len {
                return fail(
                    key("look_at_m"),
                    "a camera looking straight up or down has no defined roll",
                );
            }
        }
        if self.cameras[0].width != self.cameras[1].width
            || self.cameras[0].height != self.cameras[1].height
        {
            return fail(
                "cameras[1].width",
                "both cameras must have the same frame size",
            );
        }
        Ok(())
    }

    fn validate_sim(&self) -> Result<(), Violation> {
        let s = &self.sim;
        rate_within("sim.fps", s.fps, seconds::FRAME_RATE)?;
        if !(s.noise_sigma >= 0.0 && s.noise_sigma <= 64.0) {
            return fail(
                "sim.noise_sigma",
                format!("must be within 0..64 grey levels, got {}", s.noise_sigma),
            );
        }
        if !(s.drift_amplitude >= 0.0 && s.drift_amplitude < 0.5) {
            return fail(
                "sim.drift_amplitude",
                format!("must be within [0, 0.5), got {}", s.drift_amplitude),
            );
        }
        s.validate_light_step()?;
        s.validate_disturb()?;
        if s.light_dir.iter().all(|&v| v == 0.0) || s.light_dir.iter().any(|v| !v.is_finite()) {
            return fail("sim.light_dir", "must be a finite, non-zero direction");
        }
        if !(0.0..=255.0).contains(&s.arm_albedo) {
            return fail(
                "sim.arm_albedo",
                format!("must be a grey level 0..255, got {}", s.arm_albedo),
            );
        }
        if !(0.0..=1.0).contains(&s.ambient) {
            return fail(
                "sim.ambient",
                format!("must be within 0..1, got {}", s.ambient),
            );
        }
        for (i, b) in s.obstacles.iter().enumerate() {
            for k in 0..3 {
                if b.min_m[k] >= b.max_m[k] || b.min_m[k].is_nan() || b.max_m[k].is_nan() {
                    return fail(
                        format!("sim.obstacles[{i}].min_m"),
                        format!(
                            "min_m {:?} must be below max_m {:?} on every axis",
                            b.min_m, b.max_m
                        ),
                    );
                }
            }
            if !(0.0..=255.0).contains(&b.albedo) {
                return fail(
                    format!("sim.obstacles[{i}].albedo"),
                    "must be a grey level 0..255",
                );
            }
            if b.appear_s.is_some_and(|t| !(0.0..=86_400.0).contains(&t)) {
                return fail(
                    format!("sim.obstacles[{i}].appear_s"),
                    format!("must be within 0..86400 s, got {:?}", b.appear_s),
                );
            }
        }
        Ok(())
    }

    fn validate_dataset(&self) -> Result<(), Violation> {
        let d = &self.dataset;
        count_within(
            "dataset.frames_per_configuration",
            d.frames_per_configuration as usize,
            2..=10_000,
        )?;
        for (key, v) in [
            ("dataset.speed_fraction", d.speed_fraction),
            ("dataset.accel_fraction", d.accel_fraction),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return fail(key, format!("must be within (0, 1], got {v}"));
            }
        }
        count_within(
            "dataset.cover_candidates",
            d.cover_candidates as usize,
            1..=10_000,
        )?;
        if !(d.cover_radius_deg > 0.0 && d.cover_radius_deg.is_finite()) {
            return fail(
                "dataset.cover_radius_deg",
                format!(
                    "must be a positive number of degrees, got {}",
                    d.cover_radius_deg
                ),
            );
        }
        Ok(())
    }
}
