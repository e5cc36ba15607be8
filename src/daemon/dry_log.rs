//! The dry run's log and planner: every effect of the control plane as a
//! JSON line (goals with their plans, waypoints reached, halts decided and
//! answered, how each goal ended), and a planner that keeps the last plan
//! it made, so the log can show it and the dry arm can follow its timing.

use std::cell::RefCell;
use std::fs::File;
use std::io::{BufWriter, Write};

use serde_json::{Value, json};
use visroad_ipc::{AbortReason, GoalEvent, GoalResponse, RejectReason, WireCode};

use super::control_core::{ArmOut, Effect, GoalPlanner};
use super::goal_input::{Refusal, arm_at, blocked_on, plan_goal};
use crate::bundle::Planning;
use crate::config::Config;
use crate::plan::{ExecutionModel, PackedMask, VisualObstacle};

/// A plan and the start (learned joints) it was made from.
#[derive(Debug, Clone)]
pub struct LastPlan {
    pub start: Vec<f64>,
    pub plan: crate::plan::Plan,
}

/// The roadmap planner, remembering its last plan.
pub struct Planned<'a> {
    cfg: &'a Config,
    planning: &'a Planning,
    exec: ExecutionModel,
    last: RefCell<Option<LastPlan>>,
}

impl<'a> Planned<'a> {
    pub fn new(cfg: &'a Config, planning: &'a Planning, exec: ExecutionModel) -> Self {
        Self {
            cfg,
            planning,
            exec,
            last: RefCell::new(None),
        }
    }

    pub fn last(&self) -> Option<LastPlan> {
        self.last.borrow().clone()
    }
}

impl GoalPlanner for Planned<'_> {
    fn plan(
        &self,
        start: &[f64],
        goal: &[f64],
        obstacle: Option<&VisualObstacle>,
    ) -> Result<crate::plan::Plan, Refusal> {
        let plan = plan_goal(self.cfg, self.planning, &self.exec, start, goal, obstacle)?;
        *self.last.borrow_mut() = Some(LastPlan {
            start: start.to_vec(),
            plan: plan.clone(),
        });
        Ok(plan)
    }

    fn arm_silhouette(&self, pose: &[f64]) -> Option<[PackedMask; 2]> {
        arm_at(self.cfg, self.planning, pose)
    }

    fn path_blocked(&self, obstacle: &VisualObstacle, path: &[Vec<f64>]) -> Option<usize> {
        blocked_on(self.cfg, self.planning, obstacle, path)
    }
}

/// JSON lines, one per event worth a line.
pub struct Log {
    out: BufWriter<File>,
    /// `t_s` of each goal line fired, by goal index.
    fired: Vec<(usize, f64)>,
    accepted: u64,
}

/// Goal `k` is ticket `k + 1`.
fn goal_of(ticket: u64) -> u64 {
    ticket.saturating_sub(1)
}

fn learned(v: &[f64; visroad_ipc::MAX_JOINTS], n: u32) -> Vec<f64> {
    v[..(n as usize).min(v.len())].to_vec()
}

impl Log {
    pub fn new(out: BufWriter<File>) -> Self {
        Self {
            out,
            fired: Vec::new(),
            accepted: 0,
        }
    }

    pub fn line(&mut self, v: Value) -> anyhow::Result<()> {
        writeln!(self.out, "{v}")?;
        Ok(())
    }

    /// Goal line `k` fired at its `t_s`.
    pub fn fired(&mut self, k: usize, t_s: f64) {
        self.fired.push((k, t_s));
    }

    fn t_s(&self, k: u64) -> f64 {
        self.fired
            .iter()
            .find(|(g, _)| *g as u64 == k)
            .map_or(f64::NAN, |&(_, t)| t)
    }

    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    pub fn finish(mut self) -> anyhow::Result<()> {
        self.out.flush()?;
        Ok(())
    }

    /// The line for one effect, if it deserves one.
    pub fn effect(&mut self, effect: &Effect, planned: Option<&LastPlan>) -> anyhow::Result<()> {
        let v = match effect {
            Effect::Respond {
                ticket, response, ..
            } => self.response(*ticket, response, planned),
            Effect::HaltAnswer { ticket, response } => Some(json!({
                "halt": goal_of(*ticket),
                "halted": response.halted,
                "aborted_goal": response.aborted_goal,
            })),
            Effect::Halt {
                plan_id, reason, ..
            } => Some(json!({ "halt_decided": reason, "plan_id": plan_id })),
            Effect::Arm(ArmOut::Execute { plan_id, waypoints }) => {
                Some(json!({ "execute": plan_id, "waypoints": waypoints.len() }))
            }
            Effect::Arm(ArmOut::Read) => Some(json!({ "read_position": true })),
            Effect::Stopped => Some(json!({ "stopped": true })),
            Effect::Exit(why) => Some(json!({ "exit": why.to_string() })),
            Effect::Status(_) | Effect::Ready => None,
        };
        match v {
            Some(v) => self.line(v),
            None => Ok(()),
        }
    }

    fn response(
        &mut self,
        ticket: u64,
        r: &GoalResponse,
        planned: Option<&LastPlan>,
    ) -> Option<Value> {
        let k = goal_of(ticket);
        let position = learned(&r.position_deg, r.n_joints);
        let mut v = match GoalEvent::try_from(r.event).ok()? {
            GoalEvent::Accepted => {
                self.accepted += 1;
                let mut v = json!({
                    "goal": k,
                    "t_s": self.t_s(k),
                    "plan_id": r.plan_id,
                    "goal_deg": learned(&r.goal_deg, r.n_joints),
                    "goal_sigma_deg": learned(&r.goal_sigma_deg, r.n_joints),
                });
                if let Some(p) = planned {
                    let waypoints: Vec<&[f64]> = p
                        .plan
                        .waypoints
                        .iter()
                        .map(|w| w.joints_deg.as_slice())
                        .collect();
                    v["start_deg"] = json!(p.start);
                    v["plan"] = json!({
                        "nodes": p.plan.nodes,
                        "waypoints": waypoints,
                        "length_deg": p.plan.length_deg,
                        "duration_s": p.plan.duration_s,
                        "graph": p.plan.graph.name(),
                    });
                }
                v
            }
            GoalEvent::Progress => json!({
                "goal": k,
                "reached": r.waypoints_reached.saturating_sub(1),
                "position_deg": position,
            }),
            GoalEvent::Done => {
                json!({ "goal": k, "done": r.waypoints_reached, "position_deg": position })
            }
            GoalEvent::Aborted => json!({
                "goal": k,
                "aborted": AbortReason::describe(r.reason),
                "reached": r.waypoints_reached,
                "position_deg": position,
            }),
            GoalEvent::Rejected => json!({
                "goal": k,
                "t_s": self.t_s(k),
                "rejected": RejectReason::describe(r.reason),
            }),
        };
        // The daemon's words, where it gave them.
        if let Some(why) = r.detail.get() {
            v["why"] = json!(why);
        }
        Some(v)
    }
}
