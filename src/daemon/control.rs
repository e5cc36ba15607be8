//! The control plane's tokio task: it gathers inputs (goals resolved by
//! the goal worker, halts, estimates, the serial thread's events, ticks,
//! the shutdown), stamps each with the monotonic time, hands it to the
//! [`ControlCore`], and carries the effects out: sends on channels, the
//! halt gate, systemd notifications. It decides nothing itself, and never
//! blocks: an image goal is estimated on the goal worker, a position read
//! is an event like any other, and a halt goes through the gate ahead of
//! queued serial work.

use std::collections::VecDeque;
use std::sync::mpsc::SyncSender;
use std::time::{Duration, Instant};

use tokio::sync::mpsc;
use visroad_camera::clock::monotonic_ns;
use visroad_crs::ArmError;
use visroad_ipc::WireCode as _;

use super::control_core::{ArmOut, ControlCore, ControlSettings, Effect, ExitReason, Input};
use super::estimator::EstimatorEvent;
use super::goal_input::RoadmapPlanner;
use super::goal_worker;
use super::halt_gate::HaltGate;
use super::health::Health;
use super::ipc_server::{FromIpc, IncomingGoal, ToIpc};
use super::notify::Notifier;
use super::serial::{ArmCmd, ArmEvent};
use super::taps::Taps;

/// Period of the supervision tick.
pub const TICK: Duration = Duration::from_millis(20);

/// The channels the control plane talks over.
pub struct Links {
    pub from_ipc: mpsc::Receiver<FromIpc>,
    /// To the goal worker, and its answers back.
    pub goals: SyncSender<IncomingGoal>,
    pub resolved: mpsc::Receiver<Input>,
    pub estimates: mpsc::Receiver<EstimatorEvent>,
    pub arm_events: mpsc::Receiver<ArmEvent>,
    pub to_ipc: SyncSender<ToIpc>,
    pub arm: SyncSender<ArmCmd>,
    pub gate: HaltGate,
    /// Goal responses and status for the recording and the live view.
    pub taps: Taps,
}

/// Whether the loop goes on after an effect.
enum Flow {
    Go,
    Stop,
    Exit(ExitReason),
}

/// The control plane's task.
pub struct Control {
    core: ControlCore<RoadmapPlanner>,
    links: Links,
    health: Health,
    notifier: Notifier,
    heartbeat_max_age: Duration,
    /// Inputs the effects themselves produced (a command the serial
    /// thread could not take), handled before the next one from outside.
    feedback: VecDeque<Input>,
    last_watchdog: Option<Instant>,
}

impl Control {
    pub fn new(
        settings: ControlSettings,
        arm: crate::config::ArmConfig,
        planner: RoadmapPlanner,
        links: Links,
        health: Health,
        notifier: Notifier,
    ) -> Self {
        Self {
            heartbeat_max_age: settings.heartbeat_max_age,
            core: ControlCore::new(settings, arm, planner),
            links,
            health,
            notifier,
            feedback: VecDeque::new(),
            last_watchdog: None,
        }
    }

    /// Runs until `shutdown` completes and the core has halted the arm and
    /// answered every goal (`Ok`), or until the core gives up (`Err`: the
    /// process should exit non-zero).
    pub async fn run(
        mut self,
        shutdown: impl std::future::Future<Output = ()>,
    ) -> Result<(), ExitReason> {
        tokio::pin!(shutdown);
        let mut tick = tokio::time::interval(TICK);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut shutting_down = false;
        loop {
            let input = match self.feedback.pop_front() {
                Some(i) => i,
                None => tokio::select! {
                    // Halts and the serial thread's news before new work.
                    biased;
                    Some(m) = self.links.from_ipc.recv() => match m {
                        FromIpc::Goal(g) => match goal_worker::submit(&self.links.goals, g) {
                            Some(refused) => refused,
                            None => continue,
                        },
                        FromIpc::Halt { ticket, request_id } => Input::Halt { ticket, request_id },
                        FromIpc::ClientGone(t) => Input::ClientGone(t),
                    },
                    Some(a) = self.links.arm_events.recv() => Input::Arm(a),
                    Some(i) = self.links.resolved.recv() => i,
                    Some(e) = self.links.estimates.recv() => match e {
                        EstimatorEvent::Estimate(e) => Input::Estimate(e),
                        EstimatorEvent::CamerasLost(why) => Input::CamerasLost(why),
                        EstimatorEvent::View { camera, disturbed } => Input::View { camera, disturbed },
                    },
                    _ = tick.tick() => {
                        self.feed_watchdog();
                        Input::Tick
                    }
                    _ = &mut shutdown, if !shutting_down => {
                        shutting_down = true;
                        self.notifier.stopping("halting the arm");
                        Input::Shutdown
                    }
                },
            };
            for effect in self.core.on(input, monotonic_ns()) {
                match self.apply(effect) {
                    Flow::Go => {}
                    Flow::Stop => return Ok(()),
                    Flow::Exit(why) => {
                        self.notifier.stopping(&format!("giving up: {why}"));
                        return Err(why);
                    }
                }
            }
        }
    }

    fn send_ipc(&self, msg: ToIpc) {
        if let Err(e) = self.links.to_ipc.try_send(msg) {
            tracing::warn!(error = %e, "IPC queue full; a message was dropped");
        }
    }

    /// The serial thread takes `cmd`, or `failed` is fed back as its answer.
    fn send_arm(&mut self, cmd: ArmCmd, failed: impl FnOnce(ArmError) -> ArmEvent) {
        if let Err(e) = self.links.arm.try_send(cmd) {
            let why =
                ArmError::Disconnected(format!("the serial thread is not taking commands: {e}"));
            self.feedback.push_back(Input::Arm(failed(why)));
        }
    }

    fn apply(&mut self, effect: Effect) -> Flow {
        match effect {
            Effect::Respond {
                ticket,
                response,
                last,
            } => {
                self.links.taps.goal(&response);
                self.send_ipc(ToIpc::Goal {
                    ticket,
                    response,
                    last,
                })
            }
            Effect::HaltAnswer { ticket, response } => {
                self.send_ipc(ToIpc::Halt { ticket, response })
            }
            Effect::Halt {
                plan_id,
                reason,
                token,
            } => {
                // The gate first: the serial thread acts on it whatever it is doing.
                self.links.gate.halt(plan_id, reason);
                tracing::warn!(?plan_id, reason, "halt decided");
                let asked = Instant::now();
                self.send_arm(ArmCmd::Halt { token, asked }, |e| ArmEvent::Halted {
                    token,
                    result: Err(e),
                });
            }
            Effect::Arm(ArmOut::Read) => self.send_arm(ArmCmd::Read, |e| ArmEvent::Read(Err(e))),
            Effect::Arm(ArmOut::Execute { plan_id, waypoints }) => {
                self.send_arm(ArmCmd::Execute { plan_id, waypoints }, |e| {
                    ArmEvent::Finished {
                        plan_id,
                        result: Err(e),
                        halted: false,
                    }
                })
            }
            Effect::Status(s) => {
                self.links.taps.status(&s);
                if self.notifier.enabled() {
                    let arm = visroad_ipc::ArmState::describe(s.arm_state);
                    let cams = visroad_ipc::CameraState::describe(s.camera_state);
                    let err = s.last_error().map(|e| format!("; last error: {e}"));
                    let views: String = (0..2)
                        .filter_map(|c| s.view_disturbed(c).map(|w| format!("; camera {c}: {w}")))
                        .collect();
                    self.notifier.status(&format!(
                        "arm {arm}, cameras {cams}{views}{}",
                        err.unwrap_or_default()
                    ));
                }
                self.send_ipc(ToIpc::Status(s));
            }
            Effect::Ready => self
                .notifier
                .ready("model loaded, both cameras streaming, estimating"),
            Effect::Exit(why) => return Flow::Exit(why),
            Effect::Stopped => return Flow::Stop,
        }
        Flow::Go
    }

    /// WATCHDOG=1 while every thread's heartbeat is fresh.
    fn feed_watchdog(&mut self) {
        let Some(period) = self.notifier.watchdog_interval() else {
            return;
        };
        if self.last_watchdog.is_some_and(|t| t.elapsed() < period) {
            return;
        }
        match self.health.stale(self.heartbeat_max_age) {
            None => {
                self.last_watchdog = Some(Instant::now());
                self.notifier.watchdog();
            }
            Some(thread) => tracing::error!(thread, "heartbeat stale: the watchdog is not fed"),
        }
    }
}
