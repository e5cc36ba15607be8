//! The serial thread: the one owner of the arm driver (and so of the port).
//! It reads the position while idle, so the control plane always knows a
//! recent one, streams a plan's waypoints when told to, and reports every
//! reading, every waypoint reached and how each stream ended. Halts come
//! through the [`HaltGate`]: the driver serves a request raised while it
//! waits on the line, this thread one raised between commands, so `HALT`
//! never waits behind queued work, and a plan halted before it started is
//! never streamed. A stream is never resumed, only replaced by a new plan.
//!
//! When the link is lost (a `HALT` unconfirmed, the controller silent)
//! this thread reconnects with a bounded back-off (`connect` re-reads the
//! status and the position) and reports the link down and up again; the
//! control plane refuses goals meanwhile.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use tokio::sync::mpsc;
use visroad_camera::clock::monotonic_ns;
use visroad_crs::priority::Priority;
use visroad_crs::{Arm, ArmError, Beat, Progress, State, Waypoint};

use super::halt_gate::HaltGate;
use super::health::Heartbeat;
use super::taps::Taps;

/// Longest wait for a command, so a halt raised between commands is
/// served within it even if its wake-up command was lost.
const SLICE: Duration = Duration::from_millis(5);

/// A position reading with the monotonic time it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Every axis, degrees.
    pub joints_deg: Vec<f64>,
    pub t_ns: u64,
}

/// What the control plane asks of the serial thread.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmCmd {
    /// A fresh `W2` now, answered by [`ArmEvent::Read`].
    Read,
    /// Stream these waypoints (every axis) as plan `plan_id`.
    Execute {
        plan_id: u64,
        waypoints: Vec<Waypoint>,
    },
    /// `HALT` now unless one went out since `asked` (the gate's request
    /// usually has been served by then); answered by [`ArmEvent::Halted`].
    Halt { token: u64, asked: Instant },
}

/// What the serial thread reports.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmEvent {
    /// Any `W2` reading: idle polls and polls during a move.
    Position(Reading),
    /// The answer to [`ArmCmd::Read`].
    Read(Result<Reading, ArmError>),
    /// Waypoint `index` (0-based) of plan `plan_id` reached.
    Reached {
        plan_id: u64,
        index: usize,
        at: Reading,
    },
    /// Plan `plan_id`'s stream ended: `Ok` when every waypoint was reached;
    /// `halted` when it ended because a halt was asked for.
    Finished {
        plan_id: u64,
        result: Result<(), ArmError>,
        halted: bool,
    },
    /// The answer to [`ArmCmd::Halt`]: whether the controller confirmed it.
    Halted {
        token: u64,
        result: Result<(), ArmError>,
    },
    /// An idle reading failed; the link is still up (the driver halted).
    Fault(ArmError),
    /// The link is lost; reconnecting.
    LinkDown(ArmError),
    /// Reconnected: the controller answered, its status and position re-read.
    LinkUp(Reading),
}

/// Pacing of the serial thread, and where its readings are recorded.
#[derive(Debug, Clone)]
pub struct SerialSettings {
    /// How often the idle arm's position is read.
    pub idle_poll: Duration,
    /// First and longest wait between reconnect attempts (doubling).
    pub backoff: (Duration, Duration),
    /// Every position reading and plan also goes to the recording and the
    /// live view (non-blocking sends that drop when they are behind).
    pub taps: Taps,
}

/// The link while it is down.
struct Down {
    next_try: Instant,
    backoff: Duration,
    attempts: u32,
}

struct Serial {
    arm: Box<dyn Arm + Send>,
    settings: SerialSettings,
    events: mpsc::Sender<ArmEvent>,
    gate: HaltGate,
    down: Option<Down>,
    /// When the last `HALT` went out and how it went.
    last_halt: Option<(Instant, Result<(), ArmError>)>,
    next_poll: Instant,
    /// An idle-read fault already reported.
    faulted: bool,
}

/// Runs until `stop` is set or the command channel closes.
pub fn run(
    mut arm: Box<dyn Arm + Send>,
    settings: SerialSettings,
    commands: Receiver<ArmCmd>,
    events: mpsc::Sender<ArmEvent>,
    gate: HaltGate,
    stop: Arc<AtomicBool>,
    heartbeat: Heartbeat,
) {
    // HALT within 50 ms of a decision must not wait for CPU-bound threads.
    match visroad_crs::priority::raise_this_thread() {
        p @ Priority::Unchanged { .. } => {
            tracing::warn!(?p, "serial thread keeps the default priority")
        }
        p => tracing::info!(?p, "serial thread priority raised"),
    }
    // The driver beats while it waits on the line, so a long exchange or
    // a reconnect's probes keep the watchdog fed; only a hang starves it.
    let hb = heartbeat.clone();
    arm.set_beat(Beat::new(move || hb.beat()));
    let mut s = Serial {
        arm,
        next_poll: Instant::now() + settings.idle_poll,
        settings,
        events,
        gate,
        down: None,
        last_halt: None,
        faulted: false,
    };
    while !stop.load(Ordering::Relaxed) {
        heartbeat.beat();
        s.serve_pending_halt();
        s.reconnect_if_due();
        match commands.recv_timeout(SLICE) {
            Ok(cmd) => {
                s.serve_pending_halt();
                s.command(cmd);
            }
            Err(RecvTimeoutError::Timeout) if Instant::now() >= s.next_poll => s.idle_read(),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return,
        }
    }
}

/// Sends `e` to the control plane (and a position reading to the
/// recording). A full queue loses an idle reading, never anything else:
/// those block.
fn send_event(events: &mpsc::Sender<ArmEvent>, taps: &Taps, e: ArmEvent) {
    match &e {
        ArmEvent::Position(r) => {
            taps.joints(r);
            let _ = events.try_send(e);
        }
        _ => {
            let _ = events.blocking_send(e);
        }
    }
}

impl Serial {
    fn report(&self, e: ArmEvent) {
        send_event(&self.events, &self.settings.taps, e);
    }

    /// `HALT` for a request the driver did not serve (raised between commands).
    fn serve_pending_halt(&mut self) {
        if self.gate.take_pending() {
            self.halt_now();
        }
    }

    fn halt_now(&mut self) {
        let r = self.arm.halt();
        self.halt_went_out(r.clone());
        if let Err(e) = r {
            self.check_link(&e);
        }
    }

    /// Logs the `HALT` and which decisions it served.
    fn halt_went_out(&mut self, r: Result<(), ArmError>) {
        let at = Instant::now();
        let plans = self.gate.sent(at, r.is_ok());
        match &r {
            Ok(()) => tracing::info!(?plans, "HALT sent"),
            Err(e) => tracing::error!(?plans, error = %e, "HALT not confirmed"),
        }
        self.last_halt = Some((at, r));
    }

    /// Notices a lost link after a failure.
    fn check_link(&mut self, e: &ArmError) {
        if self.down.is_none() && self.arm.state() == State::Disconnected {
            tracing::error!(error = %e, "link lost; reconnecting");
            self.down = Some(Down {
                next_try: Instant::now() + self.settings.backoff.0,
                backoff: self.settings.backoff.0,
                attempts: 0,
            });
            self.report(ArmEvent::LinkDown(e.clone()));
        }
    }

    fn reconnect_if_due(&mut self) {
        let Some(d) = &mut self.down else { return };
        if Instant::now() < d.next_try {
            return;
        }
        d.attempts += 1;
        let attempt = d.attempts;
        match self.arm.connect() {
            Ok(info) => {
                tracing::info!(attempt, state = ?info.state, "reconnected");
                self.down = None;
                self.faulted = false;
                self.next_poll = Instant::now() + self.settings.idle_poll;
                self.report(ArmEvent::LinkUp(Reading {
                    joints_deg: info.position.joints_deg,
                    t_ns: monotonic_ns(),
                }));
            }
            Err(e) => {
                let d = self.down.as_mut().expect("checked above");
                d.backoff = (d.backoff * 2).min(self.settings.backoff.1);
                d.next_try = Instant::now() + d.backoff;
                tracing::warn!(attempt, error = %e, retry_in = ?d.backoff, "reconnect failed");
            }
        }
    }

    /// A `W2` now; a halt that cut it short is accounted for.
    fn read(&mut self) -> Result<Reading, ArmError> {
        if self.down.is_some() {
            return Err(ArmError::NotReady(State::Disconnected));
        }
        let r = self.arm.position().map(|p| Reading {
            joints_deg: p.joints_deg,
            t_ns: monotonic_ns(),
        });
        self.next_poll = Instant::now() + self.settings.idle_poll;
        match &r {
            Ok(_) => self.faulted = false,
            Err(ArmError::HaltRequested) => {
                let ok = self.arm.state() == State::Halted;
                self.halt_went_out(if ok { Ok(()) } else { Err(ArmError::NoPrompt) });
            }
            Err(e) => {
                let e = e.clone();
                self.check_link(&e);
            }
        }
        r
    }

    fn idle_read(&mut self) {
        if self.down.is_some() {
            return;
        }
        match self.read() {
            Ok(p) => self.report(ArmEvent::Position(p)),
            Err(ArmError::HaltRequested) => {}
            Err(e) => {
                // Reported once per fault, not once per poll.
                if !self.faulted && self.down.is_none() {
                    self.report(ArmEvent::Fault(e));
                }
                self.faulted = true;
            }
        }
    }

    fn command(&mut self, cmd: ArmCmd) {
        match cmd {
            ArmCmd::Read => {
                let r = self.read();
                self.report(ArmEvent::Read(r));
            }
            ArmCmd::Execute { plan_id, waypoints } => self.execute(plan_id, &waypoints),
            ArmCmd::Halt { token, asked } => {
                let served = self.last_halt.as_ref().filter(|(at, _)| *at >= asked);
                let result = match served {
                    Some((_, r)) => r.clone(),
                    None => {
                        self.halt_now();
                        self.last_halt
                            .as_ref()
                            .map_or(Err(ArmError::NoPrompt), |(_, r)| r.clone())
                    }
                };
                self.report(ArmEvent::Halted { token, result });
            }
        }
    }

    fn execute(&mut self, plan_id: u64, waypoints: &[Waypoint]) {
        if self.gate.cancelled(plan_id) {
            tracing::info!(plan_id, "plan halted before it started; not streamed");
            return self.report(ArmEvent::Finished {
                plan_id,
                result: Err(ArmError::HaltRequested),
                halted: true,
            });
        }
        if self.down.is_some() {
            return self.report(ArmEvent::Finished {
                plan_id,
                result: Err(ArmError::NotReady(State::Disconnected)),
                halted: false,
            });
        }
        self.settings.taps.plan(plan_id, waypoints);
        let (events, taps) = (self.events.clone(), self.settings.taps.clone());
        let report = |e: ArmEvent| send_event(&events, &taps, e);
        let result = self.arm.stream(waypoints, &mut |p: Progress| match p {
            Progress::Polled { joints_deg, .. } => report(ArmEvent::Position(Reading {
                joints_deg,
                t_ns: monotonic_ns(),
            })),
            Progress::Reached {
                index, position, ..
            } => {
                let at = Reading {
                    joints_deg: position.joints_deg,
                    t_ns: monotonic_ns(),
                };
                report(ArmEvent::Position(at.clone()));
                report(ArmEvent::Reached { plan_id, index, at });
            }
            Progress::Unsolicited(lines) => {
                tracing::warn!(?lines, "controller printed unasked")
            }
            Progress::Accepted { .. } | Progress::Failed { .. } => {}
        });
        self.next_poll = Instant::now() + self.settings.idle_poll;
        let halted = matches!(result, Err(ArmError::HaltRequested));
        if halted {
            let ok = self.arm.state() != State::Disconnected;
            self.halt_went_out(if ok { Ok(()) } else { Err(ArmError::NoPrompt) });
        }
        if let Err(e) = &result {
            let e = e.clone();
            self.check_link(&e);
        }
        self.report(ArmEvent::Finished {
            plan_id,
            result: result.map(|_| ()),
            halted,
        });
    }
}

#[cfg(test)]
mod tests {
    use std::sync::mpsc::sync_channel;

    use visroad_crs::transport::TransportError;
    use visroad_crs::{HaltSignal, MockArm};

    use super::*;
    use crate::daemon::health::Health;

    /// Runs the serial thread on `arm`, sends `cmds`, collects events until `until` matches.
    fn drive(
        mut arm: MockArm,
        gate: HaltGate,
        cmds: Vec<ArmCmd>,
        until: impl Fn(&ArmEvent) -> bool,
    ) -> Vec<ArmEvent> {
        arm.expect_set_beat().return_const(());
        let (tx, rx) = sync_channel(8);
        let (etx, mut erx) = mpsc::channel(64);
        let stop = Arc::new(AtomicBool::new(false));
        let hb = Health::new().register("serial");
        let s = stop.clone();
        let settings = SerialSettings {
            idle_poll: Duration::from_millis(20),
            backoff: (Duration::from_millis(10), Duration::from_millis(40)),
            taps: Taps::default(),
        };
        let t = std::thread::spawn(move || run(Box::new(arm), settings, rx, etx, gate, s, hb));
        for c in cmds {
            tx.send(c).unwrap();
        }
        let mut seen = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            match erx.try_recv() {
                Ok(e) => {
                    let done = until(&e);
                    seen.push(e);
                    if done {
                        break;
                    }
                }
                Err(_) => std::thread::sleep(Duration::from_millis(2)),
            }
        }
        stop.store(true, Ordering::SeqCst);
        t.join().unwrap();
        seen
    }

    fn gate() -> HaltGate {
        HaltGate::new(HaltSignal::new())
    }

    #[test]
    fn a_failing_idle_read_is_reported_once_per_fault() {
        let mut arm = MockArm::new();
        arm.expect_position()
            .returning(|| Err(ArmError::Transport(TransportError::Closed)));
        arm.expect_state().returning(|| State::Halted);
        let events = drive(arm, gate(), vec![], |_| false);
        let faults = events
            .iter()
            .filter(|e| matches!(e, ArmEvent::Fault(_)))
            .count();
        assert_eq!(faults, 1, "{events:?}");
    }

    #[test]
    fn a_stream_that_fails_ends_its_plan_with_the_error() {
        let mut arm = MockArm::new();
        arm.expect_position().returning(|| Err(ArmError::NoPrompt));
        arm.expect_state().returning(|| State::Halted);
        arm.expect_stream().returning(|_, sink| {
            sink.report(Progress::Polled {
                index: 0,
                joints_deg: vec![2.0; 6],
            });
            Err(ArmError::HaltRequested)
        });
        let g = gate();
        let events = drive(
            arm,
            g.clone(),
            vec![ArmCmd::Execute {
                plan_id: 7,
                waypoints: vec![Waypoint::new(vec![3.0; 6])],
            }],
            |e| matches!(e, ArmEvent::Finished { .. }),
        );
        let end = events.last().unwrap();
        assert_eq!(
            end,
            &ArmEvent::Finished {
                plan_id: 7,
                result: Err(ArmError::HaltRequested),
                halted: true
            }
        );
        assert!(
            events
                .iter()
                .any(|e| matches!(e, ArmEvent::Position(r) if r.joints_deg == vec![2.0; 6]))
        );
    }

    #[test]
    fn a_plan_halted_while_queued_is_never_streamed_and_the_halt_is_sent() {
        let mut arm = MockArm::new();
        arm.expect_position().returning(|| Err(ArmError::NoPrompt));
        arm.expect_state().returning(|| State::Halted);
        arm.expect_stream().times(0);
        arm.expect_halt().times(1).returning(|| Ok(()));
        let g = gate();
        g.halt(Some(4), "Preempted");
        let asked = Instant::now();
        let events = drive(
            arm,
            g.clone(),
            vec![
                ArmCmd::Execute {
                    plan_id: 4,
                    waypoints: vec![Waypoint::new(vec![3.0; 6])],
                },
                ArmCmd::Halt { token: 1, asked },
            ],
            |e| matches!(e, ArmEvent::Halted { .. }),
        );
        assert!(events.contains(&ArmEvent::Finished {
            plan_id: 4,
            result: Err(ArmError::HaltRequested),
            halted: true
        }));
        assert_eq!(
            events.last(),
            Some(&ArmEvent::Halted {
                token: 1,
                result: Ok(())
            }),
            "the halt already sent answers the request"
        );
        let h = g.history();
        assert!(h[0].sent.is_some_and(|t| t >= h[0].decided) && h[0].confirmed);
    }
}
