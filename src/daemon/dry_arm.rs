//! The arm of a dry run: it plays the serial thread's part in recorded
//! time, so a dry run goes through the same control plane as a live one
//! and stays deterministic. A plan is followed on its own timing (each
//! waypoint reached at its `t_s` after the start, linearly between), a
//! halt stops it where it is, and every reading is taken at the recorded
//! instant it is asked for. Nothing here reads a clock.

use visroad_crs::ArmError;

use super::serial::{ArmEvent, Reading};
use crate::config::ArmConfig;
use crate::plan::Plan;

/// A plan being followed.
struct Motion {
    plan_id: u64,
    start_ns: u64,
    /// Learned joints at the start.
    from: Vec<f64>,
    plan: Plan,
    reached: usize,
}

pub struct DryArm {
    arm: ArmConfig,
    /// Every axis, degrees, as of the last advance.
    joints: Vec<f64>,
    motion: Option<Motion>,
}

impl DryArm {
    /// An arm standing at `start_deg` (every axis).
    pub fn new(arm: ArmConfig, start_deg: Vec<f64>) -> Self {
        Self {
            arm,
            joints: start_deg,
            motion: None,
        }
    }

    fn learned(&self) -> Vec<f64> {
        self.arm.learned.iter().map(|&i| self.joints[i]).collect()
    }

    /// The learned joints now, when a plan is under way.
    pub fn commanded(&self) -> Option<Vec<f64>> {
        self.motion.as_ref().map(|_| self.learned())
    }

    pub fn reading(&self, t_ns: u64) -> Reading {
        Reading {
            joints_deg: self.joints.clone(),
            t_ns,
        }
    }

    /// Starts following `plan` as `plan_id`; refuses while another moves.
    pub fn execute(&mut self, plan_id: u64, plan: Plan, now_ns: u64) -> Vec<ArmEvent> {
        if let Some(m) = &self.motion {
            let e = ArmError::NotReady(visroad_crs::State::Moving);
            tracing::error!(plan_id, moving = m.plan_id, "a plan while another moves");
            return vec![ArmEvent::Finished {
                plan_id,
                result: Err(e),
                halted: false,
            }];
        }
        self.motion = Some(Motion {
            plan_id,
            start_ns: now_ns,
            from: self.learned(),
            plan,
            reached: 0,
        });
        Vec::new()
    }

    /// Stops where the arm is; the plan under way ends halted.
    pub fn halt(&mut self, now_ns: u64) -> Vec<ArmEvent> {
        let mut out = self.advance(now_ns);
        if let Some(m) = self.motion.take() {
            out.push(ArmEvent::Finished {
                plan_id: m.plan_id,
                result: Err(ArmError::HaltRequested),
                halted: true,
            });
        }
        out
    }

    /// Moves on to `now_ns`: the waypoints passed, the plan's end.
    pub fn advance(&mut self, now_ns: u64) -> Vec<ArmEvent> {
        let mut out = Vec::new();
        let Some(m) = &mut self.motion else {
            return out;
        };
        let dt = now_ns.saturating_sub(m.start_ns) as f64 / 1e9;
        let wps = &m.plan.waypoints;
        while m.reached < wps.len() && wps[m.reached].t_s <= dt {
            let at = self.arm.full_joints(&wps[m.reached].joints_deg);
            out.push(ArmEvent::Reached {
                plan_id: m.plan_id,
                index: m.reached,
                at: Reading {
                    joints_deg: at,
                    t_ns: now_ns,
                },
            });
            m.reached += 1;
        }
        let learned = between(&m.from, &m.plan, dt);
        self.joints = self.arm.full_joints(&learned);
        if m.reached == wps.len() {
            out.push(ArmEvent::Finished {
                plan_id: m.plan_id,
                result: Ok(()),
                halted: false,
            });
            self.motion = None;
        }
        out
    }
}

/// Where the plan's timing puts the arm `dt_s` after it started.
fn between(start: &[f64], plan: &Plan, dt_s: f64) -> Vec<f64> {
    let mut from = (0.0, start);
    for w in &plan.waypoints {
        if dt_s <= w.t_s {
            let span = w.t_s - from.0;
            let f = if span > 0.0 {
                ((dt_s - from.0) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return from
                .1
                .iter()
                .zip(&w.joints_deg)
                .map(|(a, b)| a + f * (b - a))
                .collect();
        }
        from = (w.t_s, &w.joints_deg);
    }
    from.1.to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, GraphKind};
    use crate::plan::Waypoint;

    fn plan() -> Plan {
        Plan {
            graph: GraphKind::Knn,
            nodes: vec![],
            path: vec![],
            waypoints: vec![
                Waypoint {
                    joints_deg: vec![10.0, 0.0, 0.0],
                    t_s: 1.0,
                },
                Waypoint {
                    joints_deg: vec![10.0, 10.0, 0.0],
                    t_s: 2.0,
                },
            ],
            length_deg: 20.0,
            duration_s: 2.0,
        }
    }

    #[test]
    fn control_dry_arm_follows_the_plan_timing_and_stops_on_a_halt() {
        let arm = Config::embedded().unwrap().arm;
        let mut a = DryArm::new(arm.clone(), arm.full_joints(&[0.0; 3]));
        assert!(a.execute(1, plan(), 0).is_empty());
        assert!(a.advance(500_000_000).is_empty());
        assert_eq!(a.commanded(), Some(vec![5.0, 0.0, 0.0]));
        let ev = a.advance(1_500_000_000);
        assert!(
            matches!(ev[..], [ArmEvent::Reached { index: 0, .. }]),
            "{ev:?}"
        );
        let ev = a.halt(1_500_000_000);
        assert!(matches!(
            ev[..],
            [ArmEvent::Finished {
                plan_id: 1,
                halted: true,
                ..
            }]
        ));
        assert_eq!(a.commanded(), None);
        assert_eq!(a.reading(0).joints_deg, arm.full_joints(&[10.0, 5.0, 0.0]));
        assert!(a.execute(2, plan(), 2_000_000_000).is_empty());
        let ev = a.advance(9_000_000_000);
        assert!(
            matches!(
                ev.last(),
                Some(ArmEvent::Finished {
                    plan_id: 2,
                    result: Ok(()),
                    ..
                })
            ),
            "{ev:?}"
        );
    }
}
