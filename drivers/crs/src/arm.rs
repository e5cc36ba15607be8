//! The `Arm` trait a daemon drives the controller through, with its
//! waypoint, position and progress types. An implementation is owned by one
//! thread (the one that owns the port); other threads stop it through a
//! [`HaltSignal`]. All angles are degrees, one per axis of the arm.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::codec::Status;
use crate::error::ArmError;
use crate::state::State;
use crate::units::Percent;

/// One absolute joint target.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Every axis, in degrees.
    pub joints_deg: Vec<f64>,
    /// `SPEED` for this move; `None` keeps the current one.
    pub speed: Option<Percent>,
}

impl Waypoint {
    pub fn new(joints_deg: Vec<f64>) -> Self {
        Self {
            joints_deg,
            speed: None,
        }
    }
}

/// A position read from the controller with `W2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    pub joints_deg: Vec<f64>,
    pub pulses: Vec<i64>,
    /// When the reply arrived.
    pub at: Instant,
}

/// What `connect` found.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerInfo {
    pub status: Status,
    pub position: Position,
    /// Whether the controller echoes commands.
    pub echo: bool,
    /// Whether the ACI → terminal handshake was needed.
    pub via_aci: bool,
    /// The state after connecting (`Idle`, `NotHomed` or `Limp`).
    pub state: State,
}

/// Progress of a stream, one event at a time, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Waypoint `index`'s `MOVE` was accepted (prompt returned).
    Accepted { index: usize },
    /// A position poll while waypoint `index` is in flight.
    Polled { index: usize, joints_deg: Vec<f64> },
    /// Waypoint `index` reached within tolerance.
    Reached {
        index: usize,
        position: Position,
        elapsed: Duration,
    },
    /// Text the controller printed unasked.
    Unsolicited(Vec<String>),
    /// Waypoint `index` failed; the arm was halted and the stream ends.
    Failed { index: usize, error: ArmError },
}

/// Where a stream's [`Progress`] goes: any `FnMut(Progress)`, e.g. a
/// closure forwarding to a channel.
pub trait ProgressSink {
    fn report(&mut self, event: Progress);
}

impl<F: FnMut(Progress)> ProgressSink for F {
    fn report(&mut self, event: Progress) {
        self(event)
    }
}

/// How a completed stream went.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamReport {
    pub reached: usize,
    /// Largest |reached − target| over all joints and waypoints, degrees.
    pub max_error_deg: f64,
    /// Time per waypoint, from `POINT` to reached.
    pub per_waypoint: Vec<Duration>,
}

/// Lets any thread ask the port's thread to halt: the driver checks it
/// while a move is in flight, sends `HALT` and returns `HaltRequested`.
#[derive(Debug, Clone, Default)]
pub struct HaltSignal(Arc<AtomicBool>);

impl HaltSignal {
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask for a halt.
    pub fn raise(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether a halt was asked for; clears the request.
    pub fn take(&self) -> bool {
        self.0.swap(false, Ordering::SeqCst)
    }
}

/// Called by the driver at least once per read slice (10 ms) while it
/// waits on the line: for a reply, between polls, through a reconnect's
/// probes. The thread that owns the driver passes its watchdog heartbeat,
/// so a long exchange still counts as alive while a hang does not.
#[derive(Clone)]
pub struct Beat(Arc<dyn Fn() + Send + Sync>);

impl Beat {
    pub fn new(f: impl Fn() + Send + Sync + 'static) -> Self {
        Self(Arc::new(f))
    }

    pub fn beat(&self) {
        (self.0)()
    }
}

impl Default for Beat {
    /// Beats nobody hears (a driver with no watchdog).
    fn default() -> Self {
        Self::new(|| {})
    }
}

impl std::fmt::Debug for Beat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Beat")
    }
}

/// A CRS arm controller. Motion refuses (before sending anything) a target
/// outside the joint limits, a controller that is not homed or is limp,
/// and a move without a fresh position reading; any error once something
/// was sent halts the arm. One waypoint is in flight at a time; a relative
/// move is never retried.
#[cfg_attr(any(test, feature = "mocks"), mockall::automock)]
pub trait Arm {
    /// Opens the conversation: prompt, `NOHELP`, `STATUS`, `SPEED`, `W2`.
    /// After `Disconnected` the port is closed: reopen it in a new driver.
    fn connect(&mut self) -> Result<ControllerInfo, ArmError>;
    /// Where the link stands.
    fn state(&self) -> State;
    /// A fresh `STATUS`.
    fn status(&mut self) -> Result<Status, ArmError>;
    /// A fresh `W2`; after a halt or fault it resynchronises first.
    fn position(&mut self) -> Result<Position, ArmError>;
    /// One absolute move, watched to completion.
    fn move_to(&mut self, target: &Waypoint) -> Result<Position, ArmError>;
    /// Moves through `waypoints` one at a time, reporting each step; all
    /// targets are checked against the limits before the first is sent.
    fn stream(
        &mut self,
        waypoints: &[Waypoint],
        progress: &mut dyn ProgressSink,
    ) -> Result<StreamReport, ArmError>;
    /// `HOME` (calibration), watched until homed and done.
    fn home(&mut self) -> Result<Position, ArmError>;
    /// `READY`, watched until at the ready pose.
    fn ready(&mut self) -> Result<Position, ArmError>;
    /// `HALT` now.
    fn halt(&mut self) -> Result<(), ArmError>;
    /// A handle other threads use to stop a move in flight.
    fn halt_signal(&self) -> HaltSignal;
    /// What to call while waiting on the line (see [`Beat`]).
    fn set_beat(&mut self, beat: Beat);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mock is usable the way a daemon's unit test needs it: a stream
    /// expectation can feed progress to the caller's sink and fail.
    #[test]
    fn mock_feeds_progress_and_errors() {
        let mut arm = MockArm::new();
        arm.expect_stream()
            .withf(|wps, _| wps.len() == 2)
            .times(1)
            .returning(|_, sink| {
                sink.report(Progress::Accepted { index: 0 });
                sink.report(Progress::Failed {
                    index: 0,
                    error: ArmError::HaltRequested,
                });
                Err(ArmError::HaltRequested)
            });
        arm.expect_halt_signal().returning(HaltSignal::new);
        let wps = vec![Waypoint::new(vec![0.0; 6]); 2];
        let mut seen = Vec::new();
        let r = arm.stream(&wps, &mut |p: Progress| seen.push(p));
        assert_eq!(r, Err(ArmError::HaltRequested));
        assert_eq!(seen.len(), 2);
        let s = arm.halt_signal();
        s.raise();
        assert!(s.take() && !s.take());
    }
}
