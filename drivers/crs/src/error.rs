//! What can go wrong talking to the controller. Each error says what was
//! sent or expected and what came back; `is_bad_input` separates targets
//! refused before anything was sent from failures of the link or the arm.

use std::time::Duration;

use crate::codec::{EncodeError, ErrorLine, StatusError, W2Error};
use crate::model::LimitError;
use crate::state::State;
use crate::transport::TransportError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    #[error("refused before sending")]
    Limit(#[from] LimitError),
    #[error("refused before sending: SPEED {asked} is above the configured maximum {max}")]
    SpeedCap { asked: u8, max: u8 },
    #[error("refused: the controller is not homed (run `home` first)")]
    NotHomed,
    #[error("refused: the arm is limp (arm power off); enable it on the controller first")]
    Limp,
    #[error("refused: the link is {0:?}; connect first")]
    NotReady(State),
    #[error("refused: no fresh position reading (read the position first)")]
    StalePosition,
    #[error(
        "pulse table mismatch on joint {joint}: W2 prints {printed_deg:.4} deg for {pulses} pulses, the table gives {table_deg:.4} deg (about {measured_ppd:.3} pulses/deg); refusing to move"
    )]
    PulseTable {
        joint: usize,
        pulses: i64,
        printed_deg: f64,
        table_deg: f64,
        measured_ppd: f64,
    },
    #[error("the controller reports {axes} axes; the configured arm has {expected}")]
    AxisCount { axes: usize, expected: usize },
    #[error("`{command}`: controller error {error}")]
    Controller { command: String, error: ErrorLine },
    #[error("controller printed unasked: {0:?}")]
    Unsolicited(Vec<String>),
    #[error("`{command}`: no prompt within {after:?}")]
    Timeout { command: String, after: Duration },
    #[error("move to {target:?} not done within its deadline {after:?}; last position {last:?}")]
    MotionDeadline {
        target: Vec<f64>,
        after: Duration,
        last: Vec<f64>,
    },
    #[error("move to {target:?} stopped at {position:?} (all axes done, not at the target)")]
    Stopped {
        target: Vec<f64>,
        position: Vec<f64>,
    },
    #[error("`{sent}`: the controller echoed `{echoed}` (garbled line?)")]
    Echo { sent: String, echoed: String },
    #[error("`{command}`: unreadable reply: {message}")]
    Reply { command: String, message: String },
    #[error("no prompt from the controller (probe, ACI handshake and sync all failed)")]
    NoPrompt,
    #[error("halted on request")]
    HaltRequested,
    #[error("the line is gone: {0}")]
    Disconnected(String),
    #[error(transparent)]
    Encode(#[from] EncodeError),
    #[error(transparent)]
    Transport(#[from] TransportError),
}

impl From<W2Error> for ArmError {
    fn from(e: W2Error) -> Self {
        ArmError::Reply {
            command: "W2".into(),
            message: e.to_string(),
        }
    }
}

impl From<StatusError> for ArmError {
    fn from(e: StatusError) -> Self {
        ArmError::Reply {
            command: "STATUS".into(),
            message: e.to_string(),
        }
    }
}

impl ArmError {
    /// A request the host refused by itself (bad target or speed), as
    /// opposed to a failure of the link or the arm.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, ArmError::Limit(_) | ArmError::SpeedCap { .. })
    }
}
