//! Waypoints and their timing under the CRS driver's execution model:
//! stop-and-go, one waypoint in flight. Each waypoint is a separate
//! rest-to-rest joint move with the controller's synchronised trapezoidal
//! profile (every joint starts and stops together) at `plan.speed_percent`
//! of each joint's maximum speed and its full acceleration, followed by the
//! driver's fixed per-waypoint cost (command round trip, completion
//! polling). The duration estimate is what the arm will take.

use crate::config::{ArmConfig, PlanConfig};
use crate::sim::trajectory::Move;

use super::validity::{Sampling, lerp_into};

/// One commanded configuration (learned joints, degrees) and the time the
/// arm is expected to have reached it, from the start of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    pub joints_deg: Vec<f64>,
    pub t_s: f64,
}

/// Speeds and costs the arm executes waypoints with.
#[derive(Debug, Clone)]
pub struct ExecutionModel {
    speed_deg_s: Vec<f64>,
    accel_deg_s2: Vec<f64>,
    overhead_s: f64,
}

impl ExecutionModel {
    /// The learned joints' limits scaled by the configured SPEED (the
    /// controller's SPEED percentage scales velocity, not acceleration).
    pub fn new(arm: &ArmConfig, plan: &PlanConfig) -> Self {
        Self {
            speed_deg_s: arm
                .learned_joints()
                .map(|j| j.max_speed_deg_s * plan.speed_percent / 100.0)
                .collect(),
            accel_deg_s2: arm.learned_joints().map(|j| j.max_accel_deg_s2).collect(),
            overhead_s: plan.waypoint_overhead_s,
        }
    }

    /// Time from being at rest at `from` to being at rest at `to` and ready
    /// for the next waypoint.
    pub fn waypoint_s(&self, from: &[f64], to: &[f64]) -> f64 {
        Move::new(from, to, &self.speed_deg_s, &self.accel_deg_s2).duration() + self.overhead_s
    }
}

/// The waypoints of the polyline `path` (its first vertex is where the arm
/// is and is not repeated): every straight piece split into equal steps of
/// at most `sampling.max_step_deg` per joint.
pub fn waypoints(path: &[Vec<f64>], sampling: &Sampling, model: &ExecutionModel) -> Vec<Waypoint> {
    let mut out: Vec<Waypoint> = Vec::new();
    let mut t = 0.0;
    for seg in path.windows(2) {
        let (a, b) = (&seg[0], &seg[1]);
        let steps = sampling.waypoint_steps(a, b);
        for s in 1..=steps {
            let mut q = vec![0.0; a.len()];
            lerp_into(a, b, s as f64 / steps as f64, &mut q);
            let from = out.last().map_or(&path[0], |w| &w.joints_deg);
            t += model.waypoint_s(from, &q);
            out.push(Waypoint {
                joints_deg: q,
                t_s: t,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn steps_are_bounded_and_durations_add_up() {
        let cfg = Config::embedded().unwrap();
        let model = ExecutionModel::new(&cfg.arm, &cfg.plan);
        let sampling = Sampling::from_config(&cfg.plan);
        let path = vec![
            vec![0.0, 0.0, 0.0],
            vec![23.0, -4.0, 1.0],
            vec![23.0, -4.0, 1.0],
            vec![-10.0, 30.0, 60.0],
        ];
        let w = waypoints(&path, &sampling, &model);
        // 23° in 5° steps: 5; the repeated vertex adds none; 60° more: 12.
        assert_eq!(w.len(), 5 + 12);
        let mut prev = &path[0];
        let mut t = 0.0;
        for wp in &w {
            for (a, b) in prev.iter().zip(&wp.joints_deg) {
                assert!((a - b).abs() <= cfg.plan.max_step_deg + 1e-9);
            }
            let dt = wp.t_s - t;
            assert!((dt - model.waypoint_s(prev, &wp.joints_deg)).abs() < 1e-12);
            assert!(dt >= cfg.plan.waypoint_overhead_s);
            t = wp.t_s;
            prev = &wp.joints_deg;
        }
        assert_eq!(w[4].joints_deg, path[1]);
        assert_eq!(w.last().unwrap().joints_deg, path[3]);
        // A 5° waist step at 90°/s, 720°/s² is triangular: 2 sqrt(5 / 720) s.
        let one = model.waypoint_s(&[0.0, 0.0, 0.0], &[5.0, 0.0, 0.0]);
        assert!((one - cfg.plan.waypoint_overhead_s - 2.0 * (5.0f64 / 720.0).sqrt()).abs() < 1e-12);
    }
}
