//! The Profile N driver: the [`Arm`] trait over RAPL-II terminal mode, on
//! any [`Transport`]. Connecting is in `connect`, moves and their
//! completion in `motion`, the one-command exchange in `link`.

mod connect;
mod link;
mod motion;
mod stale;

use std::time::{Duration, Instant};

use crate::arm::{
    Arm, Beat, ControllerInfo, HaltSignal, Position, Progress, ProgressSink, StreamReport, Waypoint,
};
use crate::codec::{Command, ErrorLine, PointName, Status, W2};
use crate::error::ArmError;
use crate::model::ArmModel;
use crate::settings::{DriverSettings, W2_REPLY_BYTES};
use crate::state::State;
use crate::transport::Transport;
use crate::units::Percent;
use link::Link;

/// Bytes of a `STATUS` reply, for its deadline (the captured one is ~700).
const STATUS_REPLY_BYTES: usize = 1024;
/// Largest |printed − table| in a `W2` before the table is called wrong:
/// the print's rounding (0.00005°) with room to spare.
const TABLE_TOLERANCE_DEG: f64 = 0.002;
/// Tries of `HALT`, each after a resync but the first.
const HALT_TRIES: u32 = 3;

/// A CRS controller on a RAPL-II terminal line.
pub struct CrsArm<T> {
    link: Link<T>,
    model: ArmModel,
    settings: DriverSettings,
    state: State,
    /// The `SPEED` in force.
    speed: Percent,
    /// The latest position reading while it still describes the arm;
    /// taken by each move, cleared by every failure.
    position: Option<Position>,
    halt: HaltSignal,
    next_point: u32,
}

impl<T: Transport> CrsArm<T> {
    /// A driver over an open port; nothing is sent until `connect`.
    pub fn new(transport: T, model: ArmModel, settings: DriverSettings) -> Self {
        let halt = HaltSignal::new();
        Self {
            link: Link::new(transport, halt.clone()),
            speed: settings.speed,
            model,
            settings,
            state: State::Closed,
            position: None,
            halt,
            next_point: 0,
        }
    }

    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    pub fn settings(&self) -> &DriverSettings {
        &self.settings
    }

    fn query_timeout(&self, reply_bytes: usize) -> Duration {
        self.settings.query_timeout + self.settings.transfer_time(reply_bytes)
    }

    fn next_point_name(&mut self) -> PointName {
        self.next_point = (self.next_point + 1) % 1000;
        PointName::new(&format!("WP{:03}", self.next_point)).expect("static shape")
    }

    /// Reports and judges text the controller printed unasked.
    fn check_unsolicited(&mut self, progress: &mut dyn ProgressSink) -> Result<(), ArmError> {
        let lines = self.link.take_unsolicited();
        if lines.is_empty() {
            return Ok(());
        }
        tracing::warn!(?lines, "controller printed unasked");
        progress.report(Progress::Unsolicited(lines.clone()));
        if let Some(error) = lines.iter().find_map(|l| ErrorLine::parse(l)) {
            return Err(ArmError::Controller {
                command: "(unasked)".into(),
                error,
            });
        }
        if self.settings.halt_on_unsolicited {
            return Err(ArmError::Unsolicited(lines));
        }
        Ok(())
    }

    /// `W2`, checked against the axis count and the pulse table.
    fn read_w2(&mut self) -> Result<Position, ArmError> {
        let t = self.query_timeout(W2_REPLY_BYTES);
        let reply = self.link.exchange(&Command::W2, t)?;
        let w2 = W2::parse(&reply.lines)?;
        self.check_table(&w2)?;
        let pos = Position {
            joints_deg: w2.joints_deg,
            pulses: w2.pulses,
            at: Instant::now(),
        };
        self.position = Some(pos.clone());
        Ok(pos)
    }

    fn check_table(&self, w2: &W2) -> Result<(), ArmError> {
        if w2.pulses.len() != self.model.axes() {
            return Err(ArmError::AxisCount {
                axes: w2.pulses.len(),
                expected: self.model.axes(),
            });
        }
        let table = self.model.pulses.to_degrees(&w2.pulses);
        for (j, (&t, &printed)) in table.iter().zip(&w2.joints_deg).enumerate() {
            if (t - printed).abs() > TABLE_TOLERANCE_DEG {
                return Err(ArmError::PulseTable {
                    joint: j,
                    pulses: w2.pulses[j],
                    printed_deg: printed,
                    table_deg: t,
                    measured_ppd: w2.pulses[j] as f64 / printed,
                });
            }
        }
        Ok(())
    }

    fn read_status(&mut self) -> Result<Status, ArmError> {
        let t = self.query_timeout(STATUS_REPLY_BYTES);
        let reply = self.link.exchange(&Command::Status, t)?;
        let status = Status::parse(&reply.lines)?;
        if status.axes() != self.model.axes() {
            return Err(ArmError::AxisCount {
                axes: status.axes(),
                expected: self.model.axes(),
            });
        }
        Ok(status)
    }

    /// The state the controller's flags put an otherwise healthy link in.
    fn state_from(status: &Status) -> State {
        if status.is_limp() {
            State::Limp
        } else if !status.is_homed() {
            State::NotHomed
        } else {
            State::Idle
        }
    }

    /// After any failure once something was sent: `HALT`, forget the
    /// position, and settle the state. A controller that does not confirm
    /// the `HALT` leaves the link `Disconnected` (the port stays open, so
    /// `connect` can take it up again; closing a port stops no motion).
    fn halt_after(&mut self, err: ArmError) -> ArmError {
        self.position = None;
        if !self.link.is_open() || matches!(err, ArmError::Disconnected(_)) {
            self.link.close();
            self.state = State::Disconnected;
            return err;
        }
        match self.send_halt() {
            Ok(()) => {
                self.state = match &err {
                    ArmError::Controller { error, .. } => State::Fault(Some(error.code)),
                    ArmError::Limp => State::Limp,
                    ArmError::PulseTable { .. } | ArmError::AxisCount { .. } => State::Fault(None),
                    _ => State::Halted,
                };
            }
            Err(halt_err) => {
                tracing::error!(%halt_err, "HALT not confirmed; the link needs a reconnect");
                self.state = State::Disconnected;
            }
        }
        err
    }

    /// `HALT` at once (no resync first: motion may be under way); when its
    /// echo does not come back, resync and try again.
    fn send_halt(&mut self) -> Result<(), ArmError> {
        let t = self.settings.query_timeout / 2 + self.settings.transfer_time(64);
        let mut last = ArmError::NoPrompt;
        for attempt in 0..HALT_TRIES {
            // A failed resync does not stop the next try: HALT is worth sending anyway.
            if attempt > 0
                && let Err(e) = self.link.resync(t)
            {
                if matches!(e, ArmError::Disconnected(_)) {
                    return Err(e);
                }
                tracing::warn!(attempt, error = %e, "no prompt to a resync before HALT");
            }
            match self.link.exchange(&Command::Halt, t) {
                // A controller error to HALT itself (e.g. after an e-stop) still
                // means it heard us.
                Ok(_) | Err(ArmError::Controller { .. }) => {
                    tracing::info!(attempt, "HALT confirmed");
                    return Ok(());
                }
                Err(e @ ArmError::Disconnected(_)) => return Err(e),
                Err(e) => {
                    tracing::warn!(attempt, error = %e, "HALT not confirmed; resyncing");
                    last = e;
                }
            }
        }
        Err(last)
    }

    fn require_queries(&self) -> Result<(), ArmError> {
        if self.state.allows_queries() && self.link.is_open() {
            Ok(())
        } else {
            Err(ArmError::NotReady(self.state))
        }
    }
}

impl<T: Transport> Arm for CrsArm<T> {
    fn connect(&mut self) -> Result<ControllerInfo, ArmError> {
        self.connect_sequence()
    }

    fn state(&self) -> State {
        self.state
    }

    fn status(&mut self) -> Result<Status, ArmError> {
        self.require_queries()?;
        let r = self.read_status().and_then(|s| {
            self.check_unsolicited(&mut |_: Progress| {})?;
            Ok(s)
        });
        match r {
            Ok(s) => {
                if matches!(self.state, State::Idle | State::NotHomed | State::Limp) {
                    self.state = Self::state_from(&s);
                }
                Ok(s)
            }
            Err(e) => Err(self.halt_after(e)),
        }
    }

    fn position(&mut self) -> Result<Position, ArmError> {
        self.require_queries()?;
        let resync = matches!(self.state, State::Halted | State::Fault(_));
        let r = (|| {
            if resync {
                let t = self.query_timeout(16);
                self.link.exchange(&Command::Empty, t)?;
                self.link.take_unsolicited();
                let s = self.read_status()?;
                self.state = Self::state_from(&s);
            }
            let p = self.read_w2()?;
            self.check_unsolicited(&mut |_: Progress| {})?;
            Ok(p)
        })();
        r.map_err(|e| self.halt_after(e))
    }

    fn move_to(&mut self, target: &Waypoint) -> Result<Position, ArmError> {
        self.check_motion(std::slice::from_ref(target))?;
        self.do_move(target, 0, &mut |_: Progress| {})
            .map_err(|e| self.halt_after(e))
    }

    fn stream(
        &mut self,
        waypoints: &[Waypoint],
        progress: &mut dyn ProgressSink,
    ) -> Result<StreamReport, ArmError> {
        self.stream_waypoints(waypoints, progress)
    }

    fn home(&mut self) -> Result<Position, ArmError> {
        self.home_arm()
    }

    fn ready(&mut self) -> Result<Position, ArmError> {
        self.ready_pose()
    }

    fn halt(&mut self) -> Result<(), ArmError> {
        // Tried whatever the state, as long as there is a port to write to.
        if !self.link.is_open() {
            return Err(ArmError::NotReady(self.state));
        }
        self.position = None;
        // The request is served by this HALT.
        let _ = self.halt.take();
        match self.send_halt() {
            Ok(()) => {
                if self.state.allows_queries() {
                    self.state = State::Halted;
                }
                Ok(())
            }
            Err(e) => {
                self.state = State::Disconnected;
                Err(e)
            }
        }
    }

    fn halt_signal(&self) -> HaltSignal {
        self.halt.clone()
    }

    fn set_beat(&mut self, beat: Beat) {
        self.link.beat = beat;
    }
}
