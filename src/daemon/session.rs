//! What happens in a session that the recording and the live view both
//! take ([`Event`]), and its JSON: estimates, goal responses, plans and
//! status, each on its topic with the schema of
//! [`crate::record::json_topics`], so that `daemon --record` and the live
//! view send the same documents.

use serde_json::{Value, json};
use visroad_crs::Waypoint;
use visroad_ipc::{
    AbortReason, ArmState, CameraState, GoalEvent, GoalResponse, Mode, RejectReason, StatusMsg,
    WireCode,
};

use super::estimator::Estimate;
use super::serial::Reading;
use crate::record::json_topics::{ESTIMATE, GOAL, JsonTopic, PLAN, STATUS};

/// One thing that happened.
#[derive(Debug, Clone)]
pub enum Event {
    Estimate(Estimate),
    /// A position reading of every axis.
    Joints(Reading),
    /// A plan as it went to the serial thread.
    Plan {
        t_ns: u64,
        plan_id: u64,
        waypoints: Vec<Waypoint>,
    },
    /// Boxed, as every large message on the daemon's queues.
    Goal {
        t_ns: u64,
        response: Box<GoalResponse>,
    },
    Status(Box<StatusMsg>),
}

impl Event {
    /// The event's JSON topic, time and document; `None` for a reading
    /// (`foxglove.JointStates`, not JSON).
    pub fn document(&self) -> Option<(&'static JsonTopic, u64, Value)> {
        Some(match self {
            Self::Estimate(e) => (&ESTIMATE, e.t_ns(), estimate(e)),
            Self::Joints(_) => return None,
            Self::Plan {
                t_ns,
                plan_id,
                waypoints,
            } => (&PLAN, *t_ns, plan(*plan_id, waypoints)),
            Self::Goal { t_ns, response } => (&GOAL, *t_ns, goal(response)),
            Self::Status(s) => (&STATUS, s.t_ns, status(s)),
        })
    }
}

/// `/estimate`
pub fn estimate(e: &Estimate) -> Value {
    json!({
        "seq": e.seq,
        "angles_deg": e.mean,
        "sigma_deg": e.sigma,
        "t_cam_ns": e.t_cam_ns,
        "latency_ns": e.latency_ns,
    })
}

/// `/goal`
pub fn goal(r: &GoalResponse) -> Value {
    let n = (r.n_joints as usize).min(r.goal_deg.len());
    let event = GoalEvent::try_from(r.event).ok();
    let reason = match event {
        Some(GoalEvent::Rejected) => Some(RejectReason::describe(r.reason)),
        Some(GoalEvent::Aborted) => Some(AbortReason::describe(r.reason)),
        _ => None,
    };
    json!({
        "request_id": r.request_id,
        "event": GoalEvent::describe(r.event),
        "reason": reason,
        "detail": r.detail.get(),
        "plan_id": r.plan_id,
        "waypoints_total": r.waypoints_total,
        "waypoints_reached": r.waypoints_reached,
        "goal_deg": &r.goal_deg[..n],
        "goal_sigma_deg": &r.goal_sigma_deg[..n],
        "position_deg": &r.position_deg[..n],
    })
}

/// `/plan`
pub fn plan(plan_id: u64, waypoints: &[Waypoint]) -> Value {
    let w: Vec<&[f64]> = waypoints.iter().map(|w| w.joints_deg.as_slice()).collect();
    json!({ "plan_id": plan_id, "waypoints_deg": w })
}

/// `/status`
pub fn status(s: &StatusMsg) -> Value {
    json!({
        "mode": Mode::describe(s.mode),
        "arm": ArmState::describe(s.arm_state),
        "cameras": CameraState::describe(s.camera_state),
        "last_error": s.last_error(),
        "views": [s.view_disturbed(0), s.view_disturbed(1)],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use visroad_ipc::ReasonText;

    #[test]
    fn a_rejected_goal_names_its_reason_and_keeps_only_its_joints() {
        let mut r = GoalResponse {
            request_id: 4,
            event: GoalEvent::Rejected as u32,
            reason: RejectReason::OutOfLimits as u32,
            n_joints: 3,
            detail: ReasonText::new("joint 2 at 200°"),
            ..Default::default()
        };
        r.goal_deg[..3].copy_from_slice(&[1.0, 2.0, 3.0]);
        let v = goal(&r);
        assert_eq!(v["event"], "Rejected");
        assert_eq!(v["reason"], "OutOfLimits");
        assert_eq!(v["detail"], "joint 2 at 200°");
        assert_eq!(v["goal_deg"], json!([1.0, 2.0, 3.0]));
        r.event = GoalEvent::Progress as u32;
        assert!(goal(&r)["reason"].is_null());
    }

    #[test]
    fn status_names_every_state() {
        let s = StatusMsg {
            mode: Mode::Sim as u32,
            arm_state: ArmState::Moving as u32,
            camera_state: CameraState::Streaming as u32,
            ..Default::default()
        };
        let v = status(&s);
        assert_eq!(
            (v["mode"].as_str(), v["arm"].as_str(), v["cameras"].as_str()),
            (Some("Sim"), Some("Moving"), Some("Streaming"))
        );
        assert_eq!(v["views"], json!([null, null]));
    }
}
