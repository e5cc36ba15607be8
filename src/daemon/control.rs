//! The control plane: one tokio task that owns the daemon's decisions.
//! It takes goals (from the IPC thread), turns them into plans from a fresh
//! position reading, hands the waypoints to the serial thread and streams
//! the goal's life back; it watches the estimates against the controller's
//! readings, and halts the arm (aborting the goal with the reason) on a
//! divergence held too long, lost cameras, a stale estimate or a driver
//! fault. A new goal while moving preempts the old one: halt, wait for the
//! stream to end, read the position again, replan.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::mpsc::SyncSender;
use std::time::{Duration, Instant};

use tokio::sync::{mpsc, oneshot};
use visroad_camera::clock::monotonic_ns;
use visroad_crs::{HaltSignal, Waypoint};
use visroad_ipc::{
    AbortReason, ArmState, CameraState, GoalEvent, GoalLimits, GoalResponse, HaltResponse,
    MAX_JOINTS, Mode, RejectReason, StatusMsg, validate_goal,
};

use super::divergence::DivergenceWatch;
use super::estimator::{Estimate, EstimatorEvent};
use super::goal_input::{GoalAngles, Refusal, goal_angles, plan_goal};
use super::health::Health;
use super::ipc_server::{FromIpc, IncomingGoal, Ticket, ToIpc, rejection};
use super::notify::Notifier;
use super::serial::{ArmCmd, ArmEvent, Reading};
use crate::bundle::Planning;
use crate::config::Config;
use crate::plan::ExecutionModel;

/// How long the controller may take to answer a position read.
const READ_TIMEOUT: Duration = Duration::from_secs(3);
/// How long a halted stream may take to end.
const HALT_TIMEOUT: Duration = Duration::from_secs(5);
/// Readings kept for interpolation.
const READINGS_KEPT: usize = 256;
/// Period of the supervision tick.
pub const TICK: Duration = Duration::from_millis(20);
/// Period of the status message.
const STATUS_PERIOD: Duration = Duration::from_millis(250);

/// Thresholds and switches of the control plane.
#[derive(Debug, Clone)]
pub struct ControlSettings {
    pub mode: Mode,
    /// Halt on divergence, lost cameras and stale estimates (not in dry runs).
    pub supervise: bool,
    pub max_goal_sigma_deg: f64,
    pub divergence_deg: f64,
    pub divergence: Duration,
    pub estimate_stale: Duration,
    pub position_fresh: Duration,
    pub heartbeat_max_age: Duration,
    pub limits: GoalLimits,
}

impl ControlSettings {
    pub fn from_config(cfg: &Config, mode: Mode, limits: GoalLimits) -> Self {
        let d = &cfg.daemon;
        Self {
            mode,
            supervise: mode != Mode::DryRun,
            max_goal_sigma_deg: d.max_goal_sigma_deg,
            divergence_deg: d.divergence_deg,
            divergence: crate::config::seconds::from_validated(d.divergence_s),
            estimate_stale: crate::config::seconds::from_validated(d.estimate_stale_s),
            position_fresh: crate::config::seconds::from_validated(d.position_fresh_s),
            heartbeat_max_age: crate::config::seconds::from_validated(d.heartbeat_max_age_s),
            limits,
        }
    }
}

/// The goal being executed.
struct Active {
    ticket: Ticket,
    request_id: u64,
    plan_id: u64,
    goal: GoalAngles,
    total: u32,
    reached: u32,
    /// Set when the control plane halted the stream, and why.
    abort: Option<AbortReason>,
}

/// The channels the control plane talks over.
pub struct Links {
    pub from_ipc: mpsc::Receiver<FromIpc>,
    pub estimates: mpsc::Receiver<EstimatorEvent>,
    pub arm_events: mpsc::Receiver<ArmEvent>,
    pub to_ipc: SyncSender<ToIpc>,
    pub arm: SyncSender<ArmCmd>,
    pub halt: HaltSignal,
}

enum Input {
    Ipc(FromIpc),
    Estimator(EstimatorEvent),
    Arm(ArmEvent),
    Tick,
    Shutdown,
}

/// The control plane's state.
pub struct Control {
    cfg: Config,
    planning: Arc<Planning>,
    exec: ExecutionModel,
    settings: ControlSettings,
    links: Links,
    health: Health,
    notifier: Notifier,
    active: Option<Active>,
    readings: VecDeque<Reading>,
    last_estimate: Option<(Estimate, Instant)>,
    divergence: DivergenceWatch,
    /// When the last fault or halt happened: readings before it are not fresh.
    fault_ns: u64,
    next_plan: u64,
    arm_state: ArmState,
    camera_state: CameraState,
    last_error: String,
    last_status: Option<Instant>,
    last_watchdog: Option<Instant>,
    ready: bool,
}

impl Control {
    pub fn new(
        cfg: Config,
        planning: Arc<Planning>,
        exec: ExecutionModel,
        settings: ControlSettings,
        links: Links,
        health: Health,
        notifier: Notifier,
    ) -> Self {
        Self {
            cfg,
            planning,
            exec,
            settings,
            links,
            health,
            notifier,
            active: None,
            readings: VecDeque::new(),
            last_estimate: None,
            divergence: DivergenceWatch::default(),
            fault_ns: 0,
            next_plan: 1,
            arm_state: ArmState::Idle,
            camera_state: CameraState::Starting,
            last_error: String::new(),
            last_status: None,
            last_watchdog: None,
            ready: false,
        }
    }

    /// Runs until `shutdown` completes, then halts the arm and answers the goal in flight.
    pub async fn run(mut self, shutdown: impl std::future::Future<Output = ()>) {
        tokio::pin!(shutdown);
        let mut tick = tokio::time::interval(TICK);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            let input = tokio::select! {
                Some(m) = self.links.from_ipc.recv() => Input::Ipc(m),
                Some(e) = self.links.estimates.recv() => Input::Estimator(e),
                Some(a) = self.links.arm_events.recv() => Input::Arm(a),
                _ = tick.tick() => Input::Tick,
                _ = &mut shutdown => Input::Shutdown,
            };
            match input {
                Input::Ipc(FromIpc::Goal(g)) => self.on_goal(g).await,
                Input::Ipc(FromIpc::Halt { ticket, request_id }) => {
                    self.on_halt(ticket, request_id)
                }
                Input::Ipc(FromIpc::ClientGone(t)) => {
                    tracing::info!(ticket = t, "a goal's client went away; the goal goes on")
                }
                Input::Estimator(e) => self.on_estimator(e),
                Input::Arm(a) => self.on_arm(a),
                Input::Tick => self.on_tick(),
                Input::Shutdown => break,
            }
        }
        self.notifier.stopping("halting the arm");
        if self.active.is_some() {
            self.stop_and_wait(AbortReason::Halted).await;
        }
        let (tx, rx) = oneshot::channel();
        if self.links.arm.try_send(ArmCmd::Halt(tx)).is_ok()
            && let Ok(Ok(Err(e))) = tokio::time::timeout(HALT_TIMEOUT, rx).await
        {
            tracing::warn!(%e, "HALT at shutdown failed");
        }
    }

    fn send(&self, msg: ToIpc) {
        if let Err(e) = self.links.to_ipc.try_send(msg) {
            tracing::warn!(error = %e, "IPC queue full; a message was dropped");
        }
    }

    fn respond(&self, ticket: Ticket, response: GoalResponse, last: bool) {
        self.send(ToIpc::Goal {
            ticket,
            response,
            last,
        });
    }

    fn reject(&self, g: &IncomingGoal, r: &Refusal) {
        tracing::info!(
            request_id = g.header.request_id,
            reason = r.reason.name(),
            why = %r.message,
            "goal rejected"
        );
        self.respond(g.ticket, rejection(g.header.request_id, r.reason), true);
    }

    fn position_now(&self) -> Option<&Reading> {
        self.readings.back()
    }

    fn response(&self, event: GoalEvent, a: &Active) -> GoalResponse {
        let mut r = GoalResponse {
            request_id: a.request_id,
            event: event as u32,
            plan_id: a.plan_id,
            n_joints: a.goal.mean.len() as u32,
            waypoints_total: a.total,
            waypoints_reached: a.reached,
            reason: match (event, a.abort) {
                (GoalEvent::Aborted, Some(r)) => r as u32,
                _ => 0,
            },
            ..Default::default()
        };
        let n = a.goal.mean.len().min(MAX_JOINTS);
        r.goal_deg[..n].copy_from_slice(&a.goal.mean[..n]);
        r.goal_sigma_deg[..n].copy_from_slice(&a.goal.sigma[..n]);
        if let Some(p) = self.position_now() {
            for (k, &i) in self.cfg.arm.learned.iter().enumerate().take(n) {
                r.position_deg[k] = p.joints_deg.get(i).copied().unwrap_or(f64::NAN);
            }
        }
        r
    }

    async fn on_goal(&mut self, g: IncomingGoal) {
        let _span = tracing::info_span!("goal", request_id = g.header.request_id).entered();
        if !self.ready {
            // Never move an arm the cameras cannot watch yet.
            return self.reject(
                &g,
                &Refusal::new(RejectReason::Busy, "the cameras are not streaming yet"),
            );
        }
        let valid = match validate_goal(&g.header, &g.payload, &self.settings.limits) {
            Ok(v) => v,
            Err((reason, why)) => return self.reject(&g, &Refusal::new(reason, why)),
        };
        let goal = match goal_angles(
            &valid,
            &self.planning.model,
            &self.planning.model_cfg,
            &self.cfg,
            self.settings.max_goal_sigma_deg,
        ) {
            Ok(a) => a,
            Err(r) => return self.reject(&g, &r),
        };
        if self.active.is_some() {
            self.stop_and_wait(AbortReason::Preempted).await;
        }
        let start = match self.fresh_position().await {
            Ok(p) => p,
            Err(why) => {
                return self.reject(&g, &Refusal::new(RejectReason::Busy, why));
            }
        };
        let learned: Vec<f64> = self
            .cfg
            .arm
            .learned
            .iter()
            .map(|&i| start.joints_deg[i])
            .collect();
        let plan = match plan_goal(&self.cfg, &self.planning, &self.exec, &learned, &goal.mean) {
            Ok(p) => p,
            Err(r) => return self.reject(&g, &r),
        };
        let plan_id = self.next_plan;
        self.next_plan += 1;
        let waypoints: Vec<Waypoint> = plan
            .waypoints
            .iter()
            .map(|w| Waypoint::new(self.cfg.arm.full_joints(&w.joints_deg)))
            .collect();
        let active = Active {
            ticket: g.ticket,
            request_id: g.header.request_id,
            plan_id,
            goal,
            total: waypoints.len() as u32,
            reached: 0,
            abort: None,
        };
        tracing::info!(
            plan_id,
            waypoints = waypoints.len(),
            nodes = ?plan.nodes,
            duration_s = plan.duration_s,
            goal = ?active.goal.mean,
            "goal accepted"
        );
        self.respond(g.ticket, self.response(GoalEvent::Accepted, &active), false);
        if waypoints.is_empty() {
            return self.respond(g.ticket, self.response(GoalEvent::Done, &active), true);
        }
        if self
            .links
            .arm
            .try_send(ArmCmd::Execute { plan_id, waypoints })
            .is_err()
        {
            let mut a = active;
            a.abort = Some(AbortReason::DriverFault);
            return self.respond(g.ticket, self.response(GoalEvent::Aborted, &a), true);
        }
        self.arm_state = ArmState::Moving;
        self.divergence.reset();
        self.active = Some(active);
    }

    /// A fresh position: the latest reading when it was taken after the
    /// last fault and is younger than `daemon.position_fresh_s` (the serial
    /// thread reads every `daemon.position_poll_s` while idle), else a `W2`
    /// taken now.
    async fn fresh_position(&mut self) -> Result<Reading, String> {
        if let Some(r) = self.readings.back()
            && r.t_ns > self.fault_ns
            && Duration::from_nanos(monotonic_ns().saturating_sub(r.t_ns))
                < self.settings.position_fresh
        {
            return Ok(r.clone());
        }
        let (tx, rx) = oneshot::channel();
        self.links
            .arm
            .try_send(ArmCmd::Read(tx))
            .map_err(|_| "the serial thread is not taking commands".to_string())?;
        let asked = monotonic_ns();
        let reading = match tokio::time::timeout(READ_TIMEOUT, rx).await {
            Ok(Ok(Ok(r))) => r,
            Ok(Ok(Err(e))) => {
                self.arm_state = ArmState::Fault;
                self.last_error = format!("position read failed: {e}");
                return Err(self.last_error.clone());
            }
            _ => return Err("no position reading within 3 s".into()),
        };
        // Never plan from a reading older than the configured freshness.
        let age = Duration::from_nanos(monotonic_ns().saturating_sub(reading.t_ns));
        if reading.t_ns < asked || age > self.settings.position_fresh {
            return Err(format!("the position reading is {age:?} old"));
        }
        self.push_reading(reading.clone());
        if self.arm_state == ArmState::Fault || self.arm_state == ArmState::Halted {
            self.arm_state = ArmState::Idle;
        }
        Ok(reading)
    }

    /// Halts the stream in flight; the goal is aborted with `reason` when it ends.
    fn stop(&mut self, reason: AbortReason) {
        if let Some(a) = &mut self.active
            && a.abort.is_none()
        {
            tracing::warn!(
                plan_id = a.plan_id,
                reason = reason.name(),
                "halting the arm"
            );
            a.abort = Some(reason);
            self.links.halt.raise();
        }
    }

    /// [`Control::stop`], then waits for the stream to end.
    async fn stop_and_wait(&mut self, reason: AbortReason) {
        self.stop(reason);
        let deadline = tokio::time::Instant::now() + HALT_TIMEOUT;
        while self.active.is_some() {
            match tokio::time::timeout_at(deadline, self.links.arm_events.recv()).await {
                Ok(Some(e)) => self.on_arm(e),
                _ => {
                    // The serial thread did not report the end: answer anyway.
                    if let Some(a) = self.active.take() {
                        self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
                    }
                    self.arm_state = ArmState::Fault;
                    self.last_error = "the serial thread did not end the halted stream".into();
                }
            }
        }
    }

    fn on_halt(&mut self, ticket: Ticket, request_id: u64) {
        let aborted = self.active.is_some();
        self.fault_ns = monotonic_ns();
        self.links.halt.raise();
        self.stop(AbortReason::Halted);
        let (tx, rx) = oneshot::channel();
        let sent = self.links.arm.try_send(ArmCmd::Halt(tx)).is_ok();
        let to_ipc = self.links.to_ipc.clone();
        self.arm_state = ArmState::Halted;
        tokio::spawn(async move {
            let halted =
                sent && matches!(tokio::time::timeout(HALT_TIMEOUT, rx).await, Ok(Ok(Ok(()))));
            let _ = to_ipc.try_send(ToIpc::Halt {
                ticket,
                response: HaltResponse {
                    request_id,
                    halted: u32::from(halted),
                    aborted_goal: u32::from(aborted),
                },
            });
        });
    }

    fn push_reading(&mut self, r: Reading) {
        if self.readings.back().is_some_and(|b| b.t_ns >= r.t_ns) {
            return;
        }
        self.readings.push_back(r);
        while self.readings.len() > READINGS_KEPT {
            self.readings.pop_front();
        }
    }

    fn on_arm(&mut self, e: ArmEvent) {
        match e {
            ArmEvent::Position(r) => {
                self.push_reading(r);
                if self.arm_state == ArmState::Disconnected {
                    self.arm_state = ArmState::Idle;
                }
            }
            ArmEvent::Reached { plan_id, index, at } => {
                self.push_reading(at);
                if let Some(a) = &mut self.active
                    && a.plan_id == plan_id
                {
                    a.reached = index as u32 + 1;
                    let a = self.active.as_ref().expect("just matched");
                    self.respond(a.ticket, self.response(GoalEvent::Progress, a), false);
                }
            }
            ArmEvent::Finished {
                plan_id,
                result,
                halted,
            } => {
                let Some(a) = self.active.take_if(|a| a.plan_id == plan_id) else {
                    return;
                };
                match result {
                    Ok(()) => {
                        tracing::info!(plan_id, "goal done");
                        self.arm_state = ArmState::Idle;
                        self.respond(a.ticket, self.response(GoalEvent::Done, &a), true);
                    }
                    Err(e) => {
                        self.fault_ns = monotonic_ns();
                        let reason = a.abort.unwrap_or(AbortReason::DriverFault);
                        self.arm_state = if halted && a.abort.is_some() {
                            ArmState::Halted
                        } else {
                            self.last_error = format!("plan {plan_id}: {e}");
                            ArmState::Fault
                        };
                        tracing::warn!(plan_id, reason = reason.name(), error = %e, "goal aborted");
                        let mut a = a;
                        a.abort = Some(reason);
                        self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
                    }
                }
            }
            ArmEvent::Fault(e) => {
                self.fault_ns = monotonic_ns();
                self.arm_state = ArmState::Fault;
                self.last_error = format!("controller: {e}");
                tracing::error!(error = %e, "controller fault");
            }
        }
    }

    fn on_estimator(&mut self, e: EstimatorEvent) {
        match e {
            EstimatorEvent::Estimate(e) => {
                self.camera_state = CameraState::Streaming;
                self.supervise(&e);
                self.last_estimate = Some((e, Instant::now()));
                if !self.ready {
                    self.ready = true;
                    self.notifier
                        .ready("model loaded, both cameras streaming, estimating");
                }
            }
            EstimatorEvent::CamerasLost(why) => {
                self.camera_state = CameraState::Lost;
                self.last_error = format!("cameras: {why}");
                if self.settings.supervise {
                    self.stop(AbortReason::CameraLost);
                }
            }
        }
    }

    /// The controller's position at `t_ns`, interpolated between readings.
    fn position_at(&self, t_ns: u64) -> Option<Vec<f64>> {
        let after = self.readings.iter().position(|r| r.t_ns >= t_ns)?;
        let b = &self.readings[after];
        if after == 0 {
            return None;
        }
        let a = &self.readings[after - 1];
        let span = (b.t_ns - a.t_ns) as f64;
        let w = if span > 0.0 {
            (t_ns - a.t_ns) as f64 / span
        } else {
            1.0
        };
        Some(
            a.joints_deg
                .iter()
                .zip(&b.joints_deg)
                .map(|(x, y)| x + w * (y - x))
                .collect(),
        )
    }

    /// Compares the estimate with the controller; halts on a held divergence.
    fn supervise(&mut self, e: &Estimate) {
        if self.active.is_none() {
            self.divergence.reset();
            return;
        }
        // An uncertain estimate is no evidence either way (the arm may pass
        // poses the model never saw); the watch bridges it only briefly.
        if e.sigma
            .iter()
            .any(|&s| s.is_nan() || s > self.settings.max_goal_sigma_deg)
        {
            return;
        }
        let Some(q) = self.position_at(e.t_ns()) else {
            return;
        };
        let worst = self
            .cfg
            .arm
            .learned
            .iter()
            .zip(&e.mean)
            .map(|(&i, m)| (m - q[i]).abs())
            .fold(0.0, f64::max);
        if worst > self.settings.divergence_deg {
            tracing::debug!(worst, "estimate and controller disagree");
        }
        let Some(held) = self.divergence.observe(
            e.t_ns(),
            worst,
            self.settings.divergence_deg,
            self.settings.divergence,
        ) else {
            return;
        };
        if self.settings.supervise {
            self.last_error = format!(
                "the estimate and the controller disagreed by up to {worst:.1}° for {held:.1?}"
            );
            self.stop(AbortReason::Diverged);
        }
    }

    fn on_tick(&mut self) {
        if self.settings.supervise && self.active.as_ref().is_some_and(|a| a.abort.is_none()) {
            let stale = self
                .last_estimate
                .as_ref()
                .is_none_or(|(_, at)| at.elapsed() > self.settings.estimate_stale);
            if stale {
                self.last_error = "no estimate within daemon.estimate_stale_s".into();
                self.stop(AbortReason::CameraLost);
            }
        }
        if self
            .last_status
            .is_none_or(|t| t.elapsed() >= STATUS_PERIOD)
        {
            self.last_status = Some(Instant::now());
            self.publish_status();
        }
        if let Some(period) = self.notifier.watchdog_interval()
            && self.last_watchdog.is_none_or(|t| t.elapsed() >= period)
        {
            match self.health.stale(self.settings.heartbeat_max_age) {
                None => {
                    self.last_watchdog = Some(Instant::now());
                    self.notifier.watchdog();
                }
                Some(thread) => {
                    tracing::error!(thread, "heartbeat stale: the watchdog is not fed");
                }
            }
        }
    }

    fn publish_status(&self) {
        let mut s = StatusMsg {
            t_ns: monotonic_ns(),
            mode: self.settings.mode as u32,
            arm_state: self.arm_state as u32,
            camera_state: self.camera_state as u32,
            ..Default::default()
        };
        s.set_last_error(&self.last_error);
        self.send(ToIpc::Status(s));
        if self.notifier.enabled() {
            self.notifier.status(&format!(
                "arm {}, cameras {}{}",
                self.arm_state.name(),
                self.camera_state.name(),
                if self.last_error.is_empty() {
                    String::new()
                } else {
                    format!("; last error: {}", self.last_error)
                }
            ));
        }
    }
}
