//! The serial thread: the one owner of the arm driver (and so of the port).
//! It reads the position while idle, so the control plane always knows a
//! recent one, streams a plan's waypoints when told to, and reports every
//! reading, every waypoint reached and how each stream ended. Other threads
//! stop a stream through the driver's [`HaltSignal`], which the driver checks
//! between polls; a stream is never resumed, only replaced by a new plan.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::Duration;

use tokio::sync::{mpsc, oneshot};
use visroad_camera::clock::monotonic_ns;
use visroad_crs::{Arm, ArmError, Progress, Waypoint};

use super::health::Heartbeat;

/// A position reading with the monotonic time it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Every axis, degrees.
    pub joints_deg: Vec<f64>,
    pub t_ns: u64,
}

/// What the control plane asks of the serial thread.
#[derive(Debug)]
pub enum ArmCmd {
    /// A fresh `W2` now.
    Read(oneshot::Sender<Result<Reading, String>>),
    /// Stream these waypoints (every axis) as plan `plan_id`.
    Execute {
        plan_id: u64,
        waypoints: Vec<Waypoint>,
    },
    /// `HALT` now (a stream in flight is stopped by the halt signal first);
    /// answers whether the controller took it.
    Halt(oneshot::Sender<Result<(), String>>),
}

/// What the serial thread reports.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmEvent {
    /// Any `W2` reading: idle polls and polls during a move.
    Position(Reading),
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
        result: Result<(), String>,
        halted: bool,
    },
    /// An idle reading failed: the link or the controller is at fault.
    Fault(String),
}

/// How often the serial thread reads the position while idle.
pub struct SerialSettings {
    pub idle_poll: Duration,
}

/// Runs until `stop` is set or the command channel closes.
pub fn run(
    mut arm: Box<dyn Arm + Send>,
    settings: SerialSettings,
    commands: Receiver<ArmCmd>,
    events: mpsc::Sender<ArmEvent>,
    stop: Arc<AtomicBool>,
    heartbeat: Heartbeat,
) {
    let report = |e: ArmEvent| {
        // A full queue loses an idle reading, never a stream's end: those block.
        match &e {
            ArmEvent::Position(_) => {
                let _ = events.try_send(e);
            }
            _ => {
                let _ = events.blocking_send(e);
            }
        }
    };
    let mut faulted = false;
    while !stop.load(Ordering::Relaxed) {
        heartbeat.beat();
        match commands.recv_timeout(settings.idle_poll) {
            Ok(ArmCmd::Read(reply)) => {
                let r = read(arm.as_mut());
                if let Ok(p) = &r {
                    faulted = false;
                    report(ArmEvent::Position(p.clone()));
                }
                let _ = reply.send(r.map_err(|e| e.to_string()));
            }
            Ok(ArmCmd::Execute { plan_id, waypoints }) => {
                let halt = arm.halt_signal();
                // A halt raised before this stream began was meant for an older one.
                let _ = halt.take();
                let result = arm.stream(&waypoints, &mut |p: Progress| {
                    heartbeat.beat();
                    match p {
                        Progress::Polled { joints_deg, .. } => {
                            report(ArmEvent::Position(Reading {
                                joints_deg,
                                t_ns: monotonic_ns(),
                            }))
                        }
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
                    }
                });
                let halted = matches!(result, Err(ArmError::HaltRequested));
                report(ArmEvent::Finished {
                    plan_id,
                    result: result.map(|_| ()).map_err(|e| e.to_string()),
                    halted,
                });
            }
            Ok(ArmCmd::Halt(reply)) => {
                let r = arm.halt().map_err(|e| e.to_string());
                let _ = reply.send(r);
            }
            Err(RecvTimeoutError::Timeout) => match read(arm.as_mut()) {
                Ok(p) => {
                    faulted = false;
                    report(ArmEvent::Position(p));
                }
                Err(e) => {
                    // Reported once per fault, not once per poll.
                    if !faulted {
                        report(ArmEvent::Fault(e.to_string()));
                    }
                    faulted = true;
                }
            },
            Err(RecvTimeoutError::Disconnected) => return,
        }
    }
}

fn read(arm: &mut dyn Arm) -> Result<Reading, ArmError> {
    let p = arm.position()?;
    Ok(Reading {
        joints_deg: p.joints_deg,
        t_ns: monotonic_ns(),
    })
}
