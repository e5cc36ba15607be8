//! Waypoints and their timing under the CRS driver's execution model:
//! stop-and-go, one waypoint in flight. Each waypoint is a rest-to-rest
//! joint move with the controller's synchronised trapezoidal profile (every
//! joint starts and stops together; [`visroad_crs::motion::SyncMove`], the
//! profile the simulated controller executes too) at the driver's SPEED
//! percentage of each joint's maximum speed and its full acceleration, sent
//! and then watched by polling until the driver counts it done
//! ([`Polling`]). The arrival times add up to what the arm will take.

use crate::config::ArmConfig;
use visroad_crs::motion::SyncMove;

use super::validity::{Sampling, lerp_into};

/// One commanded configuration (learned joints, degrees) and the time the
/// driver is expected to report it reached, from the start of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    pub joints_deg: Vec<f64>,
    pub t_s: f64,
}

/// How the driver sees one waypoint through, besides the motion itself:
/// polls start `poll_s` apart after the move is sent, and the move counts as
/// done `confirm_polls` polls after the first poll that finds the arm
/// arrived (1 for "stable over two polls"), once that poll's reply is in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polling {
    /// Sending the move and reading its acknowledgements.
    pub command_s: f64,
    /// Period of the polls while moving (0: the end of the motion is seen at once).
    pub poll_s: f64,
    /// Transfer time of the replies of the poll that completes the move.
    pub read_s: f64,
    pub confirm_polls: u32,
}

/// Speeds and costs the arm executes waypoints with.
#[derive(Debug, Clone)]
pub struct ExecutionModel {
    speed_deg_s: Vec<f64>,
    accel_deg_s2: Vec<f64>,
    polling: Polling,
}

impl ExecutionModel {
    /// The learned joints' limits, speeds scaled by the controller's SPEED
    /// `speed_percent` (which scales velocity, not acceleration).
    pub fn new(arm: &ArmConfig, speed_percent: f64, polling: Polling) -> Self {
        Self {
            speed_deg_s: arm
                .learned_joints()
                .map(|j| j.max_speed_deg_s * speed_percent / 100.0)
                .collect(),
            accel_deg_s2: arm.learned_joints().map(|j| j.max_accel_deg_s2).collect(),
            polling,
        }
    }

    /// Seconds of motion from rest at `from` to rest at `to`.
    pub fn motion_s(&self, from: &[f64], to: &[f64]) -> f64 {
        SyncMove::new(from, to, &self.speed_deg_s, &self.accel_deg_s2).duration()
    }

    /// Time from being at rest at `from` to the driver reporting `to` reached.
    pub fn waypoint_s(&self, from: &[f64], to: &[f64]) -> f64 {
        let p = &self.polling;
        let motion = self.motion_s(from, to);
        let watching = if p.poll_s > 0.0 {
            let first = (motion / p.poll_s).ceil().max(1.0);
            (first + p.confirm_polls as f64) * p.poll_s
        } else {
            motion
        };
        p.command_s + watching + p.read_s
    }
}

/// The waypoints of the polyline `path` (its first vertex is where the arm
/// is and is not repeated): every straight piece split into equal steps of at
/// most `sampling.max_step_deg` per joint.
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

    const POLLED: Polling = Polling {
        command_s: 0.04,
        poll_s: 0.15,
        read_s: 0.1,
        confirm_polls: 1,
    };

    #[test]
    fn steps_are_bounded_and_durations_add_up() {
        let cfg = Config::embedded().unwrap();
        let model = ExecutionModel::new(&cfg.arm, 50.0, POLLED);
        let sampling = Sampling::from_config(&cfg.plan);
        let path = vec![
            vec![0.0, 0.0, 0.0],
            vec![23.0, -4.0, 1.0],
            vec![23.0, -4.0, 1.0],
            vec![-10.0, 30.0, 60.0],
        ];
        let w = waypoints(&path, &sampling, &model);
        // 23° in 5° steps: 5; the repeated vertex adds none; 59° more: 12.
        assert_eq!(w.len(), 5 + 12);
        let mut prev = &path[0];
        let mut t = 0.0;
        for wp in &w {
            for (a, b) in prev.iter().zip(&wp.joints_deg) {
                assert!((a - b).abs() <= cfg.plan.max_step_deg + 1e-9);
            }
            let dt = wp.t_s - t;
            assert!((dt - model.waypoint_s(prev, &wp.joints_deg)).abs() < 1e-12);
            t = wp.t_s;
            prev = &wp.joints_deg;
        }
        assert_eq!(w[4].joints_deg, path[1]);
        assert_eq!(w.last().unwrap().joints_deg, path[3]);
    }

    #[test]
    fn a_waypoint_costs_its_motion_and_the_polls_that_see_it_done() {
        let cfg = Config::embedded().unwrap();
        // A 5° waist step at 90°/s, 720°/s² is triangular: 2 sqrt(5 / 720) s.
        let bare = Polling {
            command_s: 0.0,
            poll_s: 0.0,
            read_s: 0.0,
            confirm_polls: 0,
        };
        let (a, b) = ([0.0, 0.0, 0.0], [5.0, 0.0, 0.0]);
        let motion = 2.0 * (5.0f64 / 720.0).sqrt();
        let m = ExecutionModel::new(&cfg.arm, 50.0, bare);
        assert!((m.waypoint_s(&a, &b) - motion).abs() < 1e-12);
        // Polled every 0.15 s: the first poll after the 0.167 s motion is the
        // second, confirmed by the third, whose reply takes 0.1 s.
        let m = ExecutionModel::new(&cfg.arm, 50.0, POLLED);
        assert!((m.waypoint_s(&a, &b) - (0.04 + 3.0 * 0.15 + 0.1)).abs() < 1e-12);
        // A 2° step moves for 0.105 s: seen at the first poll, confirmed at the second.
        let c = [2.0, 1.0, -1.0];
        assert!((m.waypoint_s(&a, &c) - (0.04 + 2.0 * 0.15 + 0.1)).abs() < 1e-12);
        // A lower SPEED only slows the cruise.
        let slow = ExecutionModel::new(&cfg.arm, 10.0, bare);
        let far = [60.0, 0.0, 0.0];
        assert!((slow.waypoint_s(&a, &far) - (60.0 / 18.0 + 18.0 / 720.0)).abs() < 1e-9);
    }
}
