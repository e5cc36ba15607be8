//! What the control plane says about itself: why it takes no goal now
//! (never `Busy` for a fault: the reason names what is missing), when it
//! gives up and ends the process, and its status message.

use std::time::Duration;

use visroad_ipc::{AbortReason, CameraState, GoalEvent, ReasonText, RejectReason, StatusMsg};

use super::{ControlCore, Effect, GoalPlanner, Link};
use crate::daemon::goal_input::Refusal;

/// Why the daemon gives up (the process exits non-zero, systemd restarts it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ExitReason(pub String);

impl<P: GoalPlanner> ControlCore<P> {
    /// Why a goal cannot be taken now, if it cannot.
    pub(super) fn refusal(&self) -> Option<Refusal> {
        if self.stopping.is_some() {
            return Some(Refusal::new(
                RejectReason::Unavailable,
                "the daemon is stopping",
            ));
        }
        if !self.ready {
            // Never move an arm the cameras cannot watch yet.
            return Some(Refusal::new(
                RejectReason::Unavailable,
                "the cameras are not streaming yet",
            ));
        }
        if self.camera_state == CameraState::Lost {
            return Some(Refusal::new(
                RejectReason::Unavailable,
                format!("the cameras are lost ({})", self.last_error),
            ));
        }
        if let Some((k, why)) = self
            .disturbed
            .iter()
            .enumerate()
            .find_map(|(k, d)| d.as_ref().map(|w| (k, w)))
        {
            return Some(Refusal::new(
                RejectReason::ViewDisturbed,
                format!("camera {k}'s view is disturbed: {why}"),
            ));
        }
        if let Link::Down { .. } = self.link {
            return Some(Refusal::new(
                RejectReason::DriverFault,
                format!(
                    "the link to the controller is down, reconnecting ({})",
                    self.last_error
                ),
            ));
        }
        None
    }

    /// Ends the process when the link or the cameras stay lost too long.
    pub(super) fn check_exit(&mut self, now_ns: u64) {
        if self.exited {
            return;
        }
        let held = |since: u64| Duration::from_nanos(now_ns.saturating_sub(since));
        let why = match (self.link, self.cameras_lost_ns) {
            (Link::Down { since_ns }, _) if held(since_ns) > self.s.fault_exit => format!(
                "the link to the controller stayed down for {:.1?} (daemon.fault_exit_s): {}",
                held(since_ns),
                self.last_error
            ),
            (_, Some(since)) if held(since) > self.s.fault_exit => format!(
                "the cameras stayed lost for {:.1?} (daemon.fault_exit_s): {}",
                held(since),
                self.last_error
            ),
            _ => return,
        };
        tracing::error!(%why, "giving up");
        self.exited = true;
        // Nobody is left waiting: the goal in flight and the next are answered first.
        self.refuse_next(RejectReason::Unavailable, "the daemon is giving up");
        if let Some(mut a) = self.active.take() {
            a.abort = a.abort.or(Some((AbortReason::DriverFault, now_ns)));
            let r = self.response(GoalEvent::Aborted, &a);
            self.respond(a.ticket, r, true);
        }
        self.out.push(Effect::Exit(ExitReason(why)));
    }

    pub(super) fn status(&self, now_ns: u64) -> StatusMsg {
        let mut s = StatusMsg {
            t_ns: now_ns,
            mode: self.s.mode as u32,
            arm_state: self.arm_state as u32,
            camera_state: self.camera_state as u32,
            ..Default::default()
        };
        s.set_last_error(&self.last_error);
        for (view, why) in s.views.iter_mut().zip(&self.disturbed) {
            *view = ReasonText::new(why.as_deref().unwrap_or(""));
        }
        s
    }
}
