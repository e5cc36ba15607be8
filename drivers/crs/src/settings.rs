//! How the driver behaves on the line: speeds, tolerances, completion rule,
//! timeouts and deadlines. The defaults are the protocol note's Profile N
//! proposal (docs/crs-protocol.md §10, §11); every one is configurable.

use std::time::Duration;

use crate::model::JointSpec;
use crate::units::Percent;

/// How a move is judged complete once its `MOVE` was accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Completion {
    /// `W2` joints within tolerance of the target and stable over 2 polls.
    StableW2,
    /// `STATUS` shows every `DONE` = `Y`; then one `W2` must be within tolerance.
    DoneFlags,
}

/// Whether to try the ACI → terminal handshake when the probe gets no prompt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AciMode {
    /// Never (a C500 known to be in terminal mode).
    Off,
    /// S4's sequence, then S5's if the first got no answer.
    Auto,
    S4,
    S5,
}

/// The motion deadline `factor · max_j(Δθ_j / (v_j · SPEED%)) + slack`, capped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadlineModel {
    pub factor: f64,
    pub slack: Duration,
    pub cap: Duration,
}

/// Everything the driver needs besides the arm model and the port.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverSettings {
    /// The line's baud rate; poll periods and reply deadlines derive from it.
    pub baud: u32,
    /// `SPEED` sent at connect.
    pub speed: Percent,
    /// No waypoint may ask for more.
    pub max_speed: Percent,
    /// A joint is at its target when within this many degrees.
    pub tolerance_deg: f64,
    /// A reading is stable when no joint moved more than this since the last poll.
    pub stable_deg: f64,
    pub completion: Completion,
    pub aci: AciMode,
    /// Wait for the first prompt after the probe CR.
    pub probe_timeout: Duration,
    /// Each step of the ACI handshake.
    pub handshake_step: Duration,
    /// Queries (`W2`, `STATUS`, a bare CR), besides their transfer time.
    pub query_timeout: Duration,
    /// Configuration commands (`NOHELP`, `SPEED`, `POINT`).
    pub config_timeout: Duration,
    /// `HOME`, from its command to homed and done.
    pub home_timeout: Duration,
    pub deadline: DeadlineModel,
    /// Shortest poll period while moving.
    pub min_poll: Duration,
    /// A position reading older than this does not allow a move.
    pub position_max_age: Duration,
    /// Polls without motion, short of the target, before `STATUS` is asked why.
    pub stall_polls: u32,
    /// Text the controller prints unasked is an error (halts) rather than an event.
    pub halt_on_unsolicited: bool,
}

/// Bytes of a `W2` reply including echo and prompt (the captured 6-axis reply).
pub const W2_REPLY_BYTES: usize = 400;
/// Bytes of a `STATUS` reply including echo and prompt (the captured G3000
/// reply), for timing estimates; the driver's deadline allows for more.
pub const STATUS_REPLY_BYTES: usize = 681;

impl DriverSettings {
    /// The note's proposal at `baud`.
    pub fn profile_n(baud: u32) -> Self {
        Self {
            baud,
            speed: Percent::new(20).expect("static"),
            max_speed: Percent::new(50).expect("static"),
            tolerance_deg: 0.1,
            stable_deg: 0.02,
            completion: Completion::StableW2,
            aci: AciMode::Auto,
            probe_timeout: Duration::from_millis(500),
            handshake_step: Duration::from_millis(500),
            query_timeout: Duration::from_secs(2),
            config_timeout: Duration::from_secs(5),
            home_timeout: Duration::from_secs(60),
            deadline: DeadlineModel {
                factor: 1.5,
                slack: Duration::from_secs(2),
                cap: Duration::from_secs(120),
            },
            min_poll: Duration::from_millis(100),
            position_max_age: Duration::from_secs(2),
            stall_polls: 3,
            halt_on_unsolicited: true,
        }
    }

    /// Time `bytes` take on the line (8N1: 10 bits a byte).
    pub fn transfer_time(&self, bytes: usize) -> Duration {
        Duration::from_secs_f64(bytes as f64 * 10.0 / f64::from(self.baud.max(1)))
    }

    /// Poll period while moving: a `W2` reply's transfer time and half again
    /// (≈ 150 ms at 38400 baud), at least `min_poll`.
    pub fn poll_period(&self) -> Duration {
        self.min_poll
            .max(self.transfer_time(W2_REPLY_BYTES).mul_f64(1.5))
    }

    /// Deadline of a joint move from `from` to `to` at `speed`.
    pub fn motion_deadline(
        &self,
        joints: &[JointSpec],
        from: &[f64],
        to: &[f64],
        speed: Percent,
    ) -> Duration {
        let t = joints
            .iter()
            .zip(from.iter().zip(to))
            .map(|(j, (a, b))| (b - a).abs() / (j.max_speed_deg_s * speed.fraction()))
            .fold(0.0, f64::max);
        let d = self.deadline;
        d.slack
            .saturating_add(Duration::from_secs_f64(
                (d.factor * t).min(d.cap.as_secs_f64()),
            ))
            .min(d.cap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn w2_reply_size_is_the_captured_one() {
        let body: usize = crate::fixtures::W2_G3000.iter().map(|l| l.len() + 2).sum();
        assert_eq!(W2_REPLY_BYTES, "W2".len() + body + "\r\n>>".len());
    }

    #[test]
    fn status_reply_size_is_the_captured_one() {
        let body: usize = crate::fixtures::STATUS_G3000
            .iter()
            .map(|l| l.len() + 2)
            .sum();
        assert_eq!(
            STATUS_REPLY_BYTES,
            "STATUS\r\n".len() + body + "\r\n>>".len()
        );
    }

    #[test]
    fn poll_and_deadline_follow_the_note() {
        let s = DriverSettings::profile_n(38400);
        let p = s.poll_period().as_secs_f64();
        assert!((0.14..0.21).contains(&p), "{p}");
        assert_eq!(DriverSettings::profile_n(921_600).poll_period(), s.min_poll);
        let j = JointSpec {
            name: "j".into(),
            min_deg: -90.0,
            max_deg: 90.0,
            max_speed_deg_s: 100.0,
            max_accel_deg_s2: 400.0,
        };
        let pct = Percent::new(50).unwrap();
        // 1.5 · 20/(100·0.5) + 2 = 2.6 s
        let d = s.motion_deadline(&[j.clone(), j.clone()], &[0.0, 0.0], &[20.0, -5.0], pct);
        assert!((d.as_secs_f64() - 2.6).abs() < 1e-9, "{d:?}");
        let far = s.motion_deadline(&[j], &[0.0], &[1e6], pct);
        assert_eq!(far, Duration::from_secs(120));
    }
}
