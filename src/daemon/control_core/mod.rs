//! The control plane's decisions as a sans-IO state machine:
//! [`ControlCore::on`] takes one input (a goal, a halt, an estimate, an
//! event of the serial thread, a tick) at a time `now` and returns the
//! effects (responses, arm commands, halts, status). It reads no clock and
//! owns no channel, so every transition is tested with injected time
//! (`tests.rs`), the tokio task ([`super::control`]) only carries effects
//! out, and the dry run ([`super::dry_run`]) drives the same decisions in
//! recorded time.
//!
//! A goal is accepted only while the cameras stream, their views are
//! clear and the link is up, and only planned from a position read after
//! the last halt or fault and younger than `daemon.position_fresh_s`. A new
//! goal while moving preempts the old one: halt, wait for its stream to
//! end, read the position again, plan. Supervision halts a motion whose
//! estimate and controller disagree too long, whose estimates stop, or
//! whose cameras are lost or disturbed. A link (or the cameras) lost for
//! longer than `daemon.fault_exit_s` ends the process non-zero.
//!
//! Live obstacles ([`crate::plan::live`], with `daemon.live_obstacles`):
//! each estimate's foreground, less the arm's own silhouette at the
//! controller's position at the pair's capture time, feeds an
//! [`ObstacleWatch`]. Goals are planned around the obstacle it holds; when
//! it changes while the arm moves and blocks the rest of the path, the arm
//! is halted (through the gate, like every halt) and the goal planned again
//! from a fresh reading, or aborted `Blocked` when no way is left.

mod readings;
mod refuse;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::time::Duration;

use visroad_ipc::{
    AbortReason, ArmState, CameraState, GoalEvent, GoalResponse, HaltResponse, MAX_JOINTS, Mode,
    ReasonText, RejectReason, StatusMsg,
};

use super::divergence::DivergenceWatch;
use super::estimator::Estimate;
use super::goal_input::{GoalAngles, Refusal};
use super::ipc_server::{Ticket, rejection};
use super::serial::{ArmEvent, Reading};
use crate::config::{ArmConfig, Config};
use crate::plan::live::{Change, LiveSettings, ObstacleWatch, unexplained};
use crate::plan::{PackedMask, Plan, VisualObstacle};
use readings::Readings;
pub use refuse::ExitReason;

/// How long a position read may take before the goal waiting on it is refused.
const READ_TIMEOUT: Duration = Duration::from_secs(3);
/// How long a halted stream may take to end before it is answered anyway.
const HALT_TIMEOUT: Duration = Duration::from_secs(5);
/// Period of the status message.
const STATUS_PERIOD: Duration = Duration::from_millis(250);

/// Thresholds and switches of the control plane.
#[derive(Debug, Clone)]
pub struct ControlSettings {
    pub mode: Mode,
    /// Halt on divergence, lost cameras and stale estimates.
    pub supervise: bool,
    pub max_goal_sigma_deg: f64,
    pub divergence_deg: f64,
    pub divergence: Duration,
    pub estimate_stale: Duration,
    pub position_fresh: Duration,
    pub heartbeat_max_age: Duration,
    /// A lost link or lost cameras for this long ends the process.
    pub fault_exit: Duration,
    /// Live obstacles (`None`: off).
    pub obstacles: Option<LiveSettings>,
}

impl ControlSettings {
    pub fn from_config(cfg: &Config, mode: Mode) -> Self {
        let d = &cfg.daemon;
        Self {
            mode,
            supervise: true,
            max_goal_sigma_deg: d.max_goal_sigma_deg,
            divergence_deg: d.divergence_deg,
            divergence: crate::config::seconds::from_validated(d.divergence_s),
            estimate_stale: crate::config::seconds::from_validated(d.estimate_stale_s),
            position_fresh: crate::config::seconds::from_validated(d.position_fresh_s),
            heartbeat_max_age: crate::config::seconds::from_validated(d.heartbeat_max_age_s),
            fault_exit: crate::config::seconds::from_validated(d.fault_exit_s),
            obstacles: d.live_obstacles.then(|| LiveSettings::from_config(cfg)),
        }
    }
}

/// Plans a goal from a start, both in learned joints (degrees), and knows
/// the arm's look for the live obstacle test.
pub trait GoalPlanner {
    /// Plans around `obstacle` (seen live) as well, when given.
    fn plan(
        &self,
        start: &[f64],
        goal: &[f64],
        obstacle: Option<&VisualObstacle>,
    ) -> Result<Plan, Refusal>;

    /// The arm's own silhouette in both views at `pose` (learned joints);
    /// `None` when the planner keeps no silhouettes to tell.
    fn arm_silhouette(&self, pose: &[f64]) -> Option<[PackedMask; 2]>;

    /// The first segment of `path` (learned joints) that `obstacle` blocks.
    fn path_blocked(&self, obstacle: &VisualObstacle, path: &[Vec<f64>]) -> Option<usize>;
}

/// A goal whose angles are known (an image goal was estimated off the
/// control task).
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    pub ticket: Ticket,
    pub request_id: u64,
    pub angles: GoalAngles,
}

/// What the control plane reacts to.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    Goal(Goal),
    /// A goal refused before its angles were known (validation, σ, limits).
    GoalRefused {
        ticket: Ticket,
        request_id: u64,
        refusal: Refusal,
    },
    Halt {
        ticket: Ticket,
        request_id: u64,
    },
    ClientGone(Ticket),
    Estimate(Estimate),
    CamerasLost(String),
    /// A camera's view became disturbed (`Some(why)`) or clear again
    /// (`None`); fed by the vision front end's verdict.
    View {
        camera: usize,
        disturbed: Option<String>,
    },
    Arm(ArmEvent),
    Tick,
    Shutdown,
}

/// An arm command for the serial thread.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmOut {
    Read,
    Execute {
        plan_id: u64,
        waypoints: Vec<visroad_crs::Waypoint>,
    },
}

/// What the control plane does.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// One response of a goal's stream; `last` ends the request (boxed:
    /// with its reason text it outweighs the other variants).
    Respond {
        ticket: Ticket,
        response: Box<GoalResponse>,
        last: bool,
    },
    HaltAnswer {
        ticket: Ticket,
        response: HaltResponse,
    },
    /// Halt now, ahead of any queued arm command (the gate), and have the
    /// serial thread answer `token` when the `HALT` went out.
    Halt {
        plan_id: Option<u64>,
        reason: &'static str,
        token: u64,
    },
    Arm(ArmOut),
    /// Boxed: with the views' reasons it outweighs the other variants.
    Status(Box<StatusMsg>),
    /// Model loaded, cameras streaming: tell systemd.
    Ready,
    /// Give up: end the process non-zero.
    Exit(ExitReason),
    /// Shutdown done: the arm halted, every goal answered.
    Stopped,
}

/// The goal being executed.
#[derive(Debug, Clone)]
struct Active {
    ticket: Ticket,
    request_id: u64,
    plan_id: u64,
    goal: GoalAngles,
    total: u32,
    reached: u32,
    /// Set when the control plane halted the stream, with why and when.
    abort: Option<(AbortReason, u64)>,
    /// The abort's reason in words, where the code alone says too little.
    abort_detail: Option<String>,
    /// The planned waypoints (learned joints), for the live obstacle test.
    path: Vec<Vec<f64>>,
}

/// The link to the controller as the serial thread reported it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Link {
    Up,
    Down { since_ns: u64 },
}

/// A client's halt waiting for its `HALT` to go out.
#[derive(Debug, Clone, Copy)]
struct HaltWaiter {
    ticket: Ticket,
    request_id: u64,
    aborted_goal: bool,
}

/// The control plane's state.
pub struct ControlCore<P> {
    s: ControlSettings,
    arm: ArmConfig,
    planner: P,
    out: Vec<Effect>,
    ready: bool,
    camera_state: CameraState,
    cameras_lost_ns: Option<u64>,
    disturbed: [Option<String>; 2],
    link: Link,
    arm_state: ArmState,
    last_error: String,
    active: Option<Active>,
    /// The goal to start once the arm is still and its position fresh.
    next: Option<Goal>,
    /// When the position read the next goal waits on was asked for.
    read_asked_ns: Option<u64>,
    readings: Readings,
    last_estimate_ns: Option<u64>,
    divergence: DivergenceWatch,
    /// When the last halt or fault happened: readings before it are not fresh.
    halted_ns: u64,
    next_plan: u64,
    next_token: u64,
    halt_waiters: HashMap<u64, HaltWaiter>,
    last_status_ns: Option<u64>,
    /// Shutdown asked: the token of its `HALT` and when it was asked.
    stopping: Option<(u64, u64)>,
    shutdown_halted: bool,
    stopped: bool,
    exited: bool,
    /// Live obstacles seen (with `daemon.live_obstacles`).
    watch: Option<ObstacleWatch>,
    /// Goals halted for an obstacle on their path, to plan again by
    /// ticket: the goal's first plan id, so its responses stay one stream.
    replan: Option<u64>,
}

impl<P: GoalPlanner> ControlCore<P> {
    pub fn new(s: ControlSettings, arm: ArmConfig, planner: P) -> Self {
        let watch = s.obstacles.clone().map(ObstacleWatch::new);
        Self {
            s,
            arm,
            planner,
            out: Vec::new(),
            ready: false,
            camera_state: CameraState::Starting,
            cameras_lost_ns: None,
            disturbed: [None, None],
            link: Link::Up,
            arm_state: ArmState::Idle,
            last_error: String::new(),
            active: None,
            next: None,
            read_asked_ns: None,
            readings: Readings::default(),
            last_estimate_ns: None,
            divergence: DivergenceWatch::default(),
            halted_ns: 0,
            next_plan: 1,
            next_token: 1,
            halt_waiters: HashMap::new(),
            last_status_ns: None,
            stopping: None,
            shutdown_halted: false,
            stopped: false,
            exited: false,
            watch,
            replan: None,
        }
    }

    /// The planner, e.g. for a dry run's log.
    pub fn planner(&self) -> &P {
        &self.planner
    }

    /// The arm as the control plane sees it.
    pub fn arm_state(&self) -> ArmState {
        self.arm_state
    }

    /// Takes one input at monotonic time `now_ns`; returns what to do, in order.
    pub fn on(&mut self, input: Input, now_ns: u64) -> Vec<Effect> {
        match input {
            Input::Goal(g) => self.on_goal(g, now_ns),
            Input::GoalRefused {
                ticket,
                request_id,
                refusal,
            } => self.reject(ticket, request_id, &refusal),
            Input::Halt { ticket, request_id } => self.on_halt(ticket, request_id, now_ns),
            Input::ClientGone(t) => {
                tracing::info!(ticket = t, "a goal's client went away; the goal goes on")
            }
            Input::Estimate(e) => self.on_estimate(&e, now_ns),
            Input::CamerasLost(why) => self.on_cameras_lost(why, now_ns),
            Input::View { camera, disturbed } => self.on_view(camera, disturbed, now_ns),
            Input::Arm(e) => self.on_arm(e, now_ns),
            Input::Tick => self.on_tick(now_ns),
            Input::Shutdown => self.on_shutdown(now_ns),
        }
        std::mem::take(&mut self.out)
    }

    fn respond(&mut self, ticket: Ticket, response: GoalResponse, last: bool) {
        self.out.push(Effect::Respond {
            ticket,
            response: Box::new(response),
            last,
        });
    }

    fn reject(&mut self, ticket: Ticket, request_id: u64, r: &Refusal) {
        tracing::info!(
            request_id,
            reason = r.reason.name(),
            why = %r.message,
            "goal rejected"
        );
        self.respond(ticket, rejection(request_id, r.reason, &r.message), true);
    }

    fn response(&self, event: GoalEvent, a: &Active) -> GoalResponse {
        let mut r = GoalResponse {
            request_id: a.request_id,
            event: event as u32,
            plan_id: a.plan_id,
            n_joints: a.goal.mean.len().min(MAX_JOINTS) as u32,
            waypoints_total: a.total,
            waypoints_reached: a.reached,
            reason: match (event, a.abort) {
                (GoalEvent::Aborted, Some((r, _))) => r as u32,
                _ => 0,
            },
            ..Default::default()
        };
        if let (GoalEvent::Aborted, Some(why)) = (event, &a.abort_detail) {
            r.detail = ReasonText::new(why);
        }
        let n = a.goal.mean.len().min(MAX_JOINTS);
        r.goal_deg[..n].copy_from_slice(&a.goal.mean[..n]);
        r.goal_sigma_deg[..n].copy_from_slice(&a.goal.sigma[..n]);
        if let Some(p) = self.readings.latest() {
            for (k, &i) in self.arm.learned.iter().enumerate().take(n) {
                r.position_deg[k] = p.joints_deg.get(i).copied().unwrap_or(f64::NAN);
            }
        }
        r
    }

    fn token(&mut self) -> u64 {
        let t = self.next_token;
        self.next_token += 1;
        t
    }

    /// Halts the stream in flight (once); its goal is aborted with
    /// `reason` when the stream ends. `None` when nothing was moving.
    fn stop(&mut self, reason: AbortReason, now_ns: u64) -> Option<u64> {
        let a = self.active.as_mut().filter(|a| a.abort.is_none())?;
        a.abort = Some((reason, now_ns));
        let plan_id = a.plan_id;
        tracing::warn!(plan_id, reason = reason.name(), "halting the arm");
        self.halted_ns = now_ns;
        let token = self.token();
        self.out.push(Effect::Halt {
            plan_id: Some(plan_id),
            reason: reason.name(),
            token,
        });
        Some(token)
    }

    fn refuse_next(&mut self, reason: RejectReason, why: &str) {
        if let Some(g) = self.next.take() {
            self.read_asked_ns = None;
            self.reject(g.ticket, g.request_id, &Refusal::new(reason, why));
        }
    }

    fn on_goal(&mut self, g: Goal, now_ns: u64) {
        let _span = tracing::info_span!("goal", request_id = g.request_id).entered();
        if let Some(r) = self.refusal() {
            return self.reject(g.ticket, g.request_id, &r);
        }
        self.refuse_next(
            RejectReason::Busy,
            "a newer goal replaced this one before it started",
        );
        self.stop(AbortReason::Preempted, now_ns);
        self.next = Some(g);
        self.advance(now_ns);
    }

    /// Starts the next goal when nothing moves and a fresh position is
    /// known; else asks for what is missing.
    fn advance(&mut self, now_ns: u64) {
        if self.next.is_none() || self.active.is_some() {
            return;
        }
        let fresh = self
            .readings
            .fresh(
                now_ns,
                self.halted_ns,
                self.s.position_fresh.as_nanos() as u64,
            )
            .cloned();
        match fresh {
            Some(r) => {
                let g = self.next.take().expect("checked above");
                self.read_asked_ns = None;
                self.start(g, &r, now_ns);
            }
            None if self.read_asked_ns.is_none() => {
                self.read_asked_ns = Some(now_ns);
                self.out.push(Effect::Arm(ArmOut::Read));
            }
            None => {}
        }
    }

    fn start(&mut self, g: Goal, at: &Reading, now_ns: u64) {
        let _span = tracing::info_span!("goal", request_id = g.request_id).entered();
        let start: Option<Vec<f64>> = self
            .arm
            .learned
            .iter()
            .map(|&i| at.joints_deg.get(i).copied())
            .collect();
        let Some(start) = start else {
            let r = Refusal::new(
                RejectReason::DriverFault,
                "the position reading lacks a learned joint",
            );
            return self.reject(g.ticket, g.request_id, &r);
        };
        let obstacle = self.watch.as_ref().and_then(|w| w.obstacle());
        let replanned = self.replan.take() == Some(g.ticket);
        let plan = match self.planner.plan(&start, &g.angles.mean, obstacle) {
            Ok(p) => p,
            Err(mut r) => {
                if obstacle.is_some() && r.reason == RejectReason::NoPath {
                    r = Refusal::new(
                        RejectReason::Blocked,
                        format!("an obstacle the cameras see blocks the way: {}", r.message),
                    );
                }
                if replanned {
                    return self.abort_replan(g, r, now_ns);
                }
                return self.reject(g.ticket, g.request_id, &r);
            }
        };
        let plan_id = self.next_plan;
        self.next_plan += 1;
        let waypoints: Vec<visroad_crs::Waypoint> = plan
            .waypoints
            .iter()
            .map(|w| visroad_crs::Waypoint::new(self.arm.full_joints(&w.joints_deg)))
            .collect();
        let a = Active {
            ticket: g.ticket,
            request_id: g.request_id,
            plan_id,
            goal: g.angles,
            total: waypoints.len() as u32,
            reached: 0,
            abort: None,
            abort_detail: None,
            path: plan
                .waypoints
                .iter()
                .map(|w| w.joints_deg.clone())
                .collect(),
        };
        tracing::info!(
            plan_id,
            waypoints = waypoints.len(),
            nodes = ?plan.nodes,
            duration_s = plan.duration_s,
            goal = ?a.goal.mean,
            "goal accepted"
        );
        self.respond(a.ticket, self.response(GoalEvent::Accepted, &a), false);
        if waypoints.is_empty() {
            return self.respond(a.ticket, self.response(GoalEvent::Done, &a), true);
        }
        self.out
            .push(Effect::Arm(ArmOut::Execute { plan_id, waypoints }));
        self.arm_state = ArmState::Moving;
        self.divergence.reset();
        // Staleness counts from the start, not from an estimate long gone.
        self.last_estimate_ns = self.last_estimate_ns.map(|t| t.max(now_ns));
        self.active = Some(a);
    }

    /// A goal halted for an obstacle could not be planned again: it ends
    /// `Aborted(Blocked)`, with why in the reply and in the status.
    fn abort_replan(&mut self, g: Goal, r: Refusal, now_ns: u64) {
        let why = format!(
            "halted for an obstacle on the path; no new plan: {}",
            r.message
        );
        tracing::warn!(request_id = g.request_id, %why, "goal aborted");
        self.last_error = format!("Blocked: {why}");
        let a = Active {
            ticket: g.ticket,
            request_id: g.request_id,
            plan_id: 0,
            goal: g.angles,
            total: 0,
            reached: 0,
            abort: Some((AbortReason::Blocked, now_ns)),
            abort_detail: Some(why),
            path: Vec::new(),
        };
        self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
    }

    /// Feeds the pair's foreground, less the arm at the controller's
    /// position then, to the watch; halts a motion whose remaining path the
    /// changed obstacle blocks.
    fn watch_obstacles(&mut self, e: &Estimate, now_ns: u64) {
        let (Some(watch), Some(fg)) = (self.watch.as_mut(), e.foreground.as_ref()) else {
            return;
        };
        // The controller's position at the capture, else its latest while
        // fresh: the arm moved little since, and what it moved does not persist.
        let fresh = self.s.position_fresh.as_nanos() as u64;
        let Some(q) = self.readings.at(e.t_ns()).or_else(|| {
            self.readings
                .latest()
                .filter(|r| e.t_ns().abs_diff(r.t_ns) <= fresh)
                .map(|r| r.joints_deg.clone())
        }) else {
            return;
        };
        let pose: Vec<f64> = self
            .arm
            .learned
            .iter()
            .map(|&i| q.get(i).copied().unwrap_or(f64::NAN))
            .collect();
        let Some(arm) = self.planner.arm_silhouette(&pose) else {
            return;
        };
        let change = watch.observe(e.t_ns(), unexplained(fg, &arm));
        if change == Change::Same {
            return;
        }
        let cells = watch.held_cells();
        tracing::info!(?change, ?cells, "live obstacle");
        let Some(obstacle) = watch.obstacle() else {
            return;
        };
        let Some(a) = self.active.as_ref().filter(|a| a.abort.is_none()) else {
            return;
        };
        let mut rest = vec![pose];
        rest.extend(
            a.path[(a.reached as usize).min(a.path.len())..]
                .iter()
                .cloned(),
        );
        let Some(segment) = self.planner.path_blocked(obstacle, &rest) else {
            return;
        };
        let why = format!(
            "an obstacle seen in both views ({} and {} cells) blocks the path {} waypoint(s) ahead",
            cells[0],
            cells[1],
            segment + 1
        );
        self.last_error = format!("Blocked: {why}");
        if self.stop(AbortReason::Blocked, now_ns).is_some()
            && let Some(a) = self.active.as_mut()
        {
            a.abort_detail = Some(why);
        }
    }

    fn on_halt(&mut self, ticket: Ticket, request_id: u64, now_ns: u64) {
        self.refuse_next(
            RejectReason::Unavailable,
            "a halt came before this goal started",
        );
        let aborted_goal = self.active.as_ref().is_some_and(|a| a.abort.is_none());
        let token = match self.stop(AbortReason::Halted, now_ns) {
            Some(t) => t,
            None => {
                let token = self.token();
                tracing::warn!(plan_id = ?self.active.as_ref().map(|a| a.plan_id), "halting the arm (client)");
                self.out.push(Effect::Halt {
                    plan_id: self.active.as_ref().map(|a| a.plan_id),
                    reason: AbortReason::Halted.name(),
                    token,
                });
                token
            }
        };
        self.halted_ns = now_ns;
        if self.link == Link::Up {
            self.arm_state = ArmState::Halted;
        }
        self.halt_waiters.insert(
            token,
            HaltWaiter {
                ticket,
                request_id,
                aborted_goal,
            },
        );
    }

    fn on_estimate(&mut self, e: &Estimate, now_ns: u64) {
        self.camera_state = CameraState::Streaming;
        self.cameras_lost_ns = None;
        self.last_estimate_ns = Some(now_ns);
        self.supervise(e, now_ns);
        self.watch_obstacles(e, now_ns);
        if !self.ready {
            self.ready = true;
            self.out.push(Effect::Ready);
        }
    }

    fn on_cameras_lost(&mut self, why: String, now_ns: u64) {
        self.camera_state = CameraState::Lost;
        self.cameras_lost_ns.get_or_insert(now_ns);
        self.last_error = format!("cameras: {why}");
        self.refuse_next(RejectReason::Unavailable, "the cameras are lost");
        if self.s.supervise {
            self.stop(AbortReason::CameraLost, now_ns);
        }
    }

    fn on_view(&mut self, camera: usize, disturbed: Option<String>, now_ns: u64) {
        let Some(slot) = self.disturbed.get_mut(camera) else {
            return tracing::warn!(camera, "a view verdict for a camera that does not exist");
        };
        *slot = disturbed.clone();
        let Some(why) = disturbed else {
            return tracing::info!(camera, "view healthy again");
        };
        tracing::warn!(camera, %why, "view disturbed");
        // A moved or covered view makes old cells meaningless.
        if let Some(w) = self.watch.as_mut() {
            w.reset();
        }
        self.last_error = format!("camera {camera}'s view is disturbed: {why}");
        self.refuse_next(RejectReason::ViewDisturbed, &self.last_error.clone());
        // Not a matter of `supervise`: a dry run's recorded frames are what
        // the daemon would have seen, so it halts on them as the daemon would.
        if self.stop(AbortReason::ViewDisturbed, now_ns).is_some() {
            let why = self.last_error.clone();
            if let Some(a) = self.active.as_mut() {
                a.abort_detail = Some(why);
            }
        }
    }

    fn on_arm(&mut self, e: ArmEvent, now_ns: u64) {
        match e {
            ArmEvent::Position(r) => self.readings.push(r),
            ArmEvent::Read(r) => self.on_read(r, now_ns),
            ArmEvent::Reached { plan_id, index, at } => {
                self.readings.push(at);
                if let Some(a) = self.active.as_mut().filter(|a| a.plan_id == plan_id) {
                    a.reached = index as u32 + 1;
                    let a = a.clone();
                    let r = self.response(GoalEvent::Progress, &a);
                    self.respond(a.ticket, r, false);
                }
            }
            ArmEvent::Finished {
                plan_id, result, ..
            } => self.on_finished(plan_id, result, now_ns),
            ArmEvent::Halted { token, result } => {
                if let Err(e) = &result {
                    self.last_error = format!("HALT: {e}");
                }
                if self.stopping.is_some_and(|(t, _)| t == token) {
                    self.shutdown_halted = true;
                }
                if let Some(w) = self.halt_waiters.remove(&token) {
                    self.out.push(Effect::HaltAnswer {
                        ticket: w.ticket,
                        response: HaltResponse {
                            request_id: w.request_id,
                            halted: u32::from(result.is_ok()),
                            aborted_goal: u32::from(w.aborted_goal),
                        },
                    });
                }
            }
            ArmEvent::Fault(e) => {
                self.halted_ns = now_ns;
                self.arm_state = ArmState::Fault;
                self.last_error = format!("controller: {e}");
                tracing::error!(error = %e, "controller fault");
            }
            ArmEvent::LinkDown(e) => {
                self.halted_ns = now_ns;
                self.link = Link::Down { since_ns: now_ns };
                self.arm_state = ArmState::Disconnected;
                self.last_error = format!("link lost: {e}");
                tracing::error!(error = %e, "link to the controller lost; refusing goals until it is back");
                let why = self.last_error.clone();
                self.refuse_next(RejectReason::DriverFault, &why);
            }
            ArmEvent::LinkUp(r) => {
                tracing::info!("link to the controller back; taking goals");
                self.link = Link::Up;
                self.arm_state = ArmState::Idle;
                self.readings.push(r);
            }
        }
        if self.stopping.is_some() {
            self.maybe_stopped(now_ns);
        }
    }

    fn on_read(&mut self, r: Result<Reading, visroad_crs::ArmError>, now_ns: u64) {
        self.read_asked_ns = None;
        match r {
            Ok(r) => {
                self.readings.push(r);
                if matches!(self.arm_state, ArmState::Fault | ArmState::Halted) {
                    self.arm_state = ArmState::Idle;
                }
            }
            // A halt cut the read short; the goal still waits for one.
            Err(visroad_crs::ArmError::HaltRequested) => {}
            Err(e) => {
                self.last_error = format!("position read failed: {e}");
                let why = self.last_error.clone();
                return self.refuse_next(RejectReason::DriverFault, &why);
            }
        }
        self.advance(now_ns);
    }

    fn on_finished(
        &mut self,
        plan_id: u64,
        result: Result<(), visroad_crs::ArmError>,
        now_ns: u64,
    ) {
        let Some(mut a) = self.active.take_if(|a| a.plan_id == plan_id) else {
            return;
        };
        match result {
            Ok(()) => {
                tracing::info!(plan_id, "goal done");
                self.arm_state = ArmState::Idle;
                self.respond(a.ticket, self.response(GoalEvent::Done, &a), true);
            }
            Err(e) => {
                self.halted_ns = now_ns;
                let reason = match a.abort {
                    Some((r, _)) => r,
                    None => {
                        self.last_error = format!("plan {plan_id}: {e}");
                        AbortReason::DriverFault
                    }
                };
                if self.link == Link::Up {
                    self.arm_state = if a.abort.is_some() {
                        ArmState::Halted
                    } else {
                        ArmState::Fault
                    };
                }
                a.abort = Some((reason, now_ns));
                // Halted for an obstacle: plan again from a fresh reading,
                // unless a newer goal, a halt or the shutdown came since.
                if reason == AbortReason::Blocked && self.next.is_none() && self.stopping.is_none()
                {
                    tracing::info!(plan_id, "halted for an obstacle: planning the goal again");
                    self.replan = Some(a.ticket);
                    self.next = Some(Goal {
                        ticket: a.ticket,
                        request_id: a.request_id,
                        angles: a.goal,
                    });
                } else {
                    tracing::warn!(plan_id, reason = reason.name(), error = %e, "goal aborted");
                    self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
                }
            }
        }
        self.advance(now_ns);
    }

    /// Compares the estimate with the controller; halts on a held divergence.
    fn supervise(&mut self, e: &Estimate, now_ns: u64) {
        if self.active.is_none() {
            self.divergence.reset();
            return;
        }
        // An estimate the acceptance rule would not act on (uncertain,
        // unseen, or a view that fits several poses) is no evidence either
        // way: the arm may pass poses the model never saw or cannot tell
        // apart, and halting on a confidently wrong estimate is as wrong as
        // moving on one. The watch bridges such estimates only briefly.
        if e.refused.is_some()
            || e.sigma
                .iter()
                .any(|&s| s.is_nan() || s > self.s.max_goal_sigma_deg)
        {
            return;
        }
        let Some(q) = self.readings.at(e.t_ns()) else {
            return;
        };
        let worst = self
            .arm
            .learned
            .iter()
            .zip(&e.mean)
            .map(|(&i, m)| (m - q.get(i).copied().unwrap_or(f64::NAN)).abs())
            .fold(0.0, f64::max);
        let Some(held) =
            self.divergence
                .observe(e.t_ns(), worst, self.s.divergence_deg, self.s.divergence)
        else {
            return;
        };
        if self.s.supervise {
            self.last_error = format!(
                "the estimate and the controller disagreed by up to {worst:.1}° for {held:.1?}"
            );
            self.stop(AbortReason::Diverged, now_ns);
        }
    }

    fn on_tick(&mut self, now_ns: u64) {
        let ago = |t: u64| Duration::from_nanos(now_ns.saturating_sub(t));
        let moving = self.active.as_ref().is_some_and(|a| a.abort.is_none());
        if self.s.supervise && moving {
            let stale = self
                .last_estimate_ns
                .is_none_or(|t| ago(t) > self.s.estimate_stale);
            if stale {
                self.last_error = "no estimate within daemon.estimate_stale_s".into();
                self.stop(AbortReason::CameraLost, now_ns);
            }
        }
        let halt_overdue = self
            .active
            .as_ref()
            .and_then(|a| a.abort)
            .is_some_and(|(_, at)| ago(at) > HALT_TIMEOUT);
        if halt_overdue && let Some(a) = self.active.take() {
            // The serial thread did not report the end: answer anyway.
            self.arm_state = ArmState::Fault;
            self.last_error = format!("plan {}: the halted stream did not end", a.plan_id);
            self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
            self.advance(now_ns);
        }
        if self.read_asked_ns.is_some_and(|t| ago(t) > READ_TIMEOUT) {
            self.read_asked_ns = None;
            self.last_error = format!("no position reading within {READ_TIMEOUT:?}");
            let why = self.last_error.clone();
            self.refuse_next(RejectReason::DriverFault, &why);
        }
        self.check_exit(now_ns);
        if self.last_status_ns.is_none_or(|t| ago(t) >= STATUS_PERIOD) {
            self.last_status_ns = Some(now_ns);
            self.out.push(Effect::Status(Box::new(self.status(now_ns))));
        }
        if self.stopping.is_some() {
            self.maybe_stopped(now_ns);
        }
    }

    fn on_shutdown(&mut self, now_ns: u64) {
        if self.stopping.is_some() {
            return;
        }
        self.refuse_next(RejectReason::Unavailable, "the daemon is stopping");
        let token = match self.stop(AbortReason::Halted, now_ns) {
            Some(t) => t,
            None => {
                let token = self.token();
                self.out.push(Effect::Halt {
                    plan_id: None,
                    reason: "Shutdown",
                    token,
                });
                token
            }
        };
        self.stopping = Some((token, now_ns));
        self.maybe_stopped(now_ns);
    }

    /// Shutdown ends once no goal is in flight and the `HALT` went out
    /// (or could not, within the halt timeout).
    fn maybe_stopped(&mut self, now_ns: u64) {
        let Some((_, since)) = self.stopping.filter(|_| !self.stopped) else {
            return;
        };
        let waited = Duration::from_nanos(now_ns.saturating_sub(since)) > HALT_TIMEOUT;
        if waited && let Some(a) = self.active.take() {
            self.respond(a.ticket, self.response(GoalEvent::Aborted, &a), true);
        }
        if self.active.is_none() && (self.shutdown_halted || waited) {
            self.stopped = true;
            self.out.push(Effect::Stopped);
        }
    }
}
