//! What makes a configuration or a straight joint-space move invalid, and
//! how finely moves are sampled.
//!
//! Floor and self contact are checked along the whole move, by a bound on
//! how fast the arm can move ([`StaticCheck::segment`]). What is only known
//! at samples (the visual obstacle, judged by the nearest stored
//! silhouette) is sampled: a move a → b is split into `waypoint_steps`
//! equal steps (no joint moves more than `max_step_deg` in one) and each
//! step into `ceil(max_step_deg / check_step_deg)` check intervals.
//! Waypoints are therefore always among the checked samples: no waypoint of
//! a plan is a configuration nobody looked at.

use std::fmt;

use crate::config::{ArmConfig, PlanConfig};
use crate::kinematics::collision::{self, Collision};

/// Why a configuration is not allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blocker {
    /// Outside the hard limits of this learned joint (index in learned order).
    Limits {
        joint: usize,
    },
    Floor,
    SelfContact,
    /// Inside `plan.keep_out[index]`.
    KeepOut {
        index: usize,
    },
    /// Its (nearest stored) silhouette overlaps the obstacle in both views.
    Obstacle,
}

impl fmt::Display for Blocker {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Limits { joint } => write!(f, "learned joint {joint} is outside its limits"),
            Self::Floor => f.write_str("the arm would touch the floor"),
            Self::SelfContact => f.write_str("the arm would touch itself"),
            Self::KeepOut { index } => {
                write!(f, "it lies inside keep-out box plan.keep_out[{index}]")
            }
            Self::Obstacle => f.write_str(
                "the arm's silhouette there overlaps the obstacle's in both camera views",
            ),
        }
    }
}

/// Sampling resolution of straight moves (degrees of the most-moving joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub check_step_deg: f64,
    pub max_step_deg: f64,
}

impl Sampling {
    pub fn from_config(plan: &PlanConfig) -> Self {
        Self {
            check_step_deg: plan.check_step_deg,
            max_step_deg: plan.max_step_deg,
        }
    }

    /// Equal waypoint steps of the move a → b (0 when a = b).
    pub fn waypoint_steps(&self, a: &[f64], b: &[f64]) -> usize {
        let widest = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        (widest / self.max_step_deg).ceil() as usize
    }

    /// Check intervals of the move a → b: a whole number per waypoint step.
    pub fn check_intervals(&self, a: &[f64], b: &[f64]) -> usize {
        let per_step = (self.max_step_deg / self.check_step_deg).ceil().max(1.0) as usize;
        self.waypoint_steps(a, b) * per_step
    }
}

/// `a + (b - a) * t` per joint, kept between a and b despite rounding (so a
/// move between configurations inside the limits stays inside), and exactly
/// b at `t = 1`.
pub fn lerp_into(a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
    if t >= 1.0 {
        // Exactly b: a + (b - a) can round away from it.
        out.copy_from_slice(b);
        return;
    }
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        *o = (x + (y - x) * t).clamp(x.min(y), x.max(y));
    }
}

/// Joint limits, floor and self-contact of the arm model (the geometry a
/// roadmap's edges are checked against when it is built).
pub struct StaticCheck<'a> {
    arm: &'a ArmConfig,
    limits: Vec<[f64; 2]>,
    reach_m: f64,
}

fn blocker(c: Collision) -> Blocker {
    match c {
        Collision::Floor => Blocker::Floor,
        Collision::SelfContact => Blocker::SelfContact,
    }
}

impl<'a> StaticCheck<'a> {
    pub fn new(arm: &'a ArmConfig) -> Self {
        Self {
            arm,
            limits: arm.learned_joints().map(|j| j.limits_deg).collect(),
            reach_m: collision::reach_m(arm),
        }
    }

    /// Learned-joint limits in learned order.
    pub fn limits(&self) -> &[[f64; 2]] {
        &self.limits
    }

    fn margins(&self, q: &[f64]) -> collision::Margins {
        let mut full = [0.0; crate::kinematics::MAX_JOINTS];
        let n = self.arm.joints.len();
        for (f, j) in full.iter_mut().zip(&self.arm.joints) {
            *f = j.fixed_deg;
        }
        for (&slot, &v) in self.arm.learned.iter().zip(q) {
            full[slot] = v;
        }
        collision::margins(self.arm, &full[..n])
    }

    /// The first thing wrong with learned angles `q`, if any.
    pub fn point(&self, q: &[f64]) -> Option<Blocker> {
        if let Some(joint) = q
            .iter()
            .zip(&self.limits)
            .position(|(v, l)| !(v.is_finite() && *v >= l[0] && *v <= l[1]))
        {
            return Some(Blocker::Limits { joint });
        }
        self.margins(q).collision().map(blocker)
    }

    /// Floor or self contact anywhere on the move a → b between its end
    /// points (which the caller has checked; the limits hold in between).
    ///
    /// Not sampled blindly: no point of the arm moves farther than
    /// `reach_m * sum |dq_j|` (radians) over the whole move, so from a
    /// configuration with margins m the next `m / speed` of the move is
    /// free (twice the speed for gaps between two moving links). Steps are
    /// never shorter than `check_step_deg`, where the guarantee falls back to
    /// sampling.
    pub fn segment(&self, a: &[f64], b: &[f64], sampling: &Sampling) -> Option<Blocker> {
        let widest = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        if widest == 0.0 {
            return None;
        }
        let turn: f64 = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs().to_radians())
            .sum();
        let speed = self.reach_m * turn;
        let min_step = sampling.check_step_deg / widest;
        let mut q = [0.0; crate::kinematics::MAX_JOINTS];
        let q = &mut q[..a.len()];
        let mut t = 0.0;
        loop {
            lerp_into(a, b, t, q);
            let m = self.margins(q);
            if t > 0.0
                && let Some(c) = m.collision()
            {
                return Some(blocker(c));
            }
            t += (m.floor_m / speed)
                .min(m.self_m / (2.0 * speed))
                .max(min_step);
            if t >= 1.0 {
                return None;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn waypoints_fall_on_check_samples() {
        let s = Sampling {
            check_step_deg: 0.7,
            max_step_deg: 5.0,
        };
        let (a, b) = ([0.0, 10.0, -3.0], [12.0, 9.0, 4.0]);
        let w = s.waypoint_steps(&a, &b);
        let c = s.check_intervals(&a, &b);
        assert_eq!(w, 3);
        assert_eq!(c % w, 0);
        assert!(12.0 / c as f64 <= 0.7);
        assert_eq!(s.waypoint_steps(&a, &a), 0);
        let mut q = [0.0; 3];
        lerp_into(&a, &b, 1.0, &mut q);
        assert_eq!(q, b);
    }

    #[test]
    fn static_check_names_limits_floor_and_self_contact() {
        let cfg = Config::embedded().unwrap();
        let check = StaticCheck::new(&cfg.arm);
        assert_eq!(check.point(&[0.0, 0.0, 0.0]), None);
        assert_eq!(
            check.point(&[0.0, 95.0, 0.0]),
            Some(Blocker::Limits { joint: 1 })
        );
        assert_eq!(
            check.point(&[f64::NAN, 0.0, 0.0]),
            Some(Blocker::Limits { joint: 0 })
        );
        assert_eq!(check.point(&[0.0, 90.0, 100.0]), Some(Blocker::Floor));
        let sampling = Sampling::from_config(&cfg.plan);
        assert_eq!(
            check.segment(&[0.0, 0.0, 0.0], &[0.0, 0.0, 10.0], &sampling),
            None
        );
        assert_eq!(
            check.segment(&[0.0, 0.0, 0.0], &[0.0, 90.0, 100.0], &sampling),
            Some(Blocker::Floor)
        );
    }
}
