//! The CRS driver's part of the configuration: the per-joint pulse table,
//! the READY pose, Profile N behaviour (speeds, tolerances, completion rule,
//! timeouts) and the simulated controller's choices where the protocol note
//! marks the real behaviour unknown.

use serde::Deserialize;

use super::validate::{Violation, count_within, fail, millis, positive};

/// `[crs]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrsConfig {
    /// Encoder pulses per degree (signed), one per `[[arm.joints]]` entry.
    pub pulses_per_deg: Vec<f64>,
    /// Coupled motors (the A255's wrist); empty for the A465.
    #[serde(default)]
    pub coupling: Vec<CouplingConfig>,
    /// Where `READY` takes the arm, one angle per joint.
    pub ready_deg: Vec<f64>,
    pub speed_percent: u8,
    pub max_speed_percent: u8,
    pub tolerance_deg: f64,
    pub stable_deg: f64,
    pub completion: CompletionConfig,
    pub aci: AciConfig,
    pub probe_timeout_ms: u64,
    pub handshake_step_ms: u64,
    pub query_timeout_ms: u64,
    pub config_timeout_ms: u64,
    pub home_timeout_s: f64,
    pub deadline_factor: f64,
    pub deadline_slack_s: f64,
    pub deadline_cap_s: f64,
    pub min_poll_ms: u64,
    pub position_max_age_ms: u64,
    pub stall_polls: u32,
    pub halt_on_unsolicited: bool,
    pub sim: CrsSimConfig,
}

/// `[[crs.coupling]]`: motor `motor`'s count adds `ratio` times itself to joint `joint`'s.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    pub joint: usize,
    pub motor: usize,
    pub ratio: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompletionConfig {
    StableW2,
    DoneFlags,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AciConfig {
    Off,
    Auto,
    S4,
    S5,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AciReplyConfig {
    S4,
    S5,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PromptConfig {
    OnAccept,
    OnFinish,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstopOutputConfig {
    ErrorLine,
    Silent,
}

/// `[crs.sim]`: the simulated controller.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrsSimConfig {
    pub echo: bool,
    /// Assumption: when the prompt returns after a motion command.
    pub prompt: PromptConfig,
    /// Assumption: what an e-stop prints.
    pub estop_output: EstopOutputConfig,
    pub start_homed: bool,
    pub start_limp: bool,
    pub start_in_aci: bool,
    pub aci_reply: AciReplyConfig,
    pub home_deg: Vec<f64>,
    pub start_deg: Vec<f64>,
    pub speed_percent: u8,
    pub version: String,
    pub robot: String,
    pub max_linear_speed_mm_s: f64,
    /// Fault injection: seconds after its first `W2` (the connect's) the
    /// controller stops answering; 0: never.
    pub silent_after_s: f64,
}

fn percent(key: &str, v: u8) -> Result<(), Violation> {
    if (1..=100).contains(&v) {
        Ok(())
    } else {
        fail(
            key,
            format!("must be a percent of full speed, 1 to 100, got {v}"),
        )
    }
}

fn per_joint(key: &str, v: &[f64], limits: &[[f64; 2]]) -> Result<(), Violation> {
    if v.len() != limits.len() {
        return fail(
            key,
            format!(
                "expected {} angles (one per [[arm.joints]]), got {}",
                limits.len(),
                v.len()
            ),
        );
    }
    for (k, (&a, l)) in v.iter().zip(limits).enumerate() {
        if !(a.is_finite() && a >= l[0] && a <= l[1]) {
            return fail(
                key,
                format!("angle {k} = {a} lies outside joint {k}'s limits {l:?}"),
            );
        }
    }
    Ok(())
}

impl CrsConfig {
    /// Checks against the arm's joints (their limits, in order).
    pub(super) fn validate(&self, limits: &[[f64; 2]]) -> Result<(), Violation> {
        let n = limits.len();
        if self.pulses_per_deg.len() != n {
            return fail(
                "crs.pulses_per_deg",
                format!(
                    "expected {n} values (one per [[arm.joints]]), got {}",
                    self.pulses_per_deg.len()
                ),
            );
        }
        for (k, &p) in self.pulses_per_deg.iter().enumerate() {
            if !(p.is_finite() && p != 0.0) {
                return fail(
                    "crs.pulses_per_deg",
                    format!("value {k} = {p} must be a non-zero number"),
                );
            }
        }
        for (i, c) in self.coupling.iter().enumerate() {
            let key = format!("crs.coupling[{i}]");
            if c.joint >= n || c.motor >= n || c.joint == c.motor || !c.ratio.is_finite() {
                return fail(
                    key,
                    format!(
                        "joint {} and motor {} must be two different joints 0..{}",
                        c.joint,
                        c.motor,
                        n - 1
                    ),
                );
            }
            if self.coupling.iter().any(|d| d.joint == c.motor) {
                return fail(
                    key,
                    format!(
                        "motor {} is itself coupled; chains are not supported",
                        c.motor
                    ),
                );
            }
        }
        per_joint("crs.ready_deg", &self.ready_deg, limits)?;
        per_joint("crs.sim.home_deg", &self.sim.home_deg, limits)?;
        per_joint("crs.sim.start_deg", &self.sim.start_deg, limits)?;
        percent("crs.speed_percent", self.speed_percent)?;
        percent("crs.max_speed_percent", self.max_speed_percent)?;
        percent("crs.sim.speed_percent", self.sim.speed_percent)?;
        if self.speed_percent > self.max_speed_percent {
            return fail(
                "crs.speed_percent",
                format!(
                    "{} is above crs.max_speed_percent {}",
                    self.speed_percent, self.max_speed_percent
                ),
            );
        }
        positive("crs.tolerance_deg", self.tolerance_deg)?;
        positive("crs.stable_deg", self.stable_deg)?;
        positive("crs.deadline_factor", self.deadline_factor)?;
        positive(
            "crs.sim.max_linear_speed_mm_s",
            self.sim.max_linear_speed_mm_s,
        )?;
        for (key, v) in [
            ("crs.probe_timeout_ms", self.probe_timeout_ms),
            ("crs.handshake_step_ms", self.handshake_step_ms),
            ("crs.query_timeout_ms", self.query_timeout_ms),
            ("crs.config_timeout_ms", self.config_timeout_ms),
            ("crs.min_poll_ms", self.min_poll_ms),
            ("crs.position_max_age_ms", self.position_max_age_ms),
        ] {
            millis(key, v)?;
        }
        count_within("crs.stall_polls", self.stall_polls as usize, 1..=1_000)?;
        if self.sim.version.trim().is_empty() || self.sim.robot.trim().is_empty() {
            return fail("crs.sim.version", "version and robot must not be empty");
        }
        Ok(())
    }
}
