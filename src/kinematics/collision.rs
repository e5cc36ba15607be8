//! Collisions of the arm model with the floor and with itself: the checks
//! that keep synthesized datasets (and later planned paths) physical.

use nalgebra::Point3;

use super::{Capsule, forward};
use crate::config::ArmConfig;

/// Clearance kept above the floor and between links, in metres.
pub const CLEARANCE_M: f64 = 0.01;

/// Shortest distance between segments `p1q1` and `p2q2` (Ericson,
/// Real-Time Collision Detection, 5.1.9).
pub fn segment_distance(p1: Point3<f64>, q1: Point3<f64>, p2: Point3<f64>, q2: Point3<f64>) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let eps = 1e-12;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

fn capsules_touch(x: &Capsule, y: &Capsule) -> bool {
    segment_distance(x.a, x.b, y.a, y.b) < x.radius + y.radius + CLEARANCE_M
}

/// Why a configuration is not physical, if it is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Collision {
    /// A moving link dips into the floor plane z = 0.
    Floor,
    /// Two non-adjacent links touch.
    SelfContact,
}

/// Checks all joints `q_deg` against the floor and self-contact.
pub fn check(arm: &ArmConfig, q_deg: &[f64]) -> Option<Collision> {
    let caps = forward(arm, q_deg).capsules(&arm.radii_m);
    // The base column stands on the floor; every other link must clear it.
    if caps[1..]
        .iter()
        .any(|c| c.a.z.min(c.b.z) < c.radius + CLEARANCE_M)
    {
        return Some(Collision::Floor);
    }
    // Adjacent links share a joint; only non-adjacent pairs can collide.
    let non_adjacent = [(0, 2), (0, 3), (1, 3)];
    if non_adjacent
        .iter()
        .any(|&(i, j)| capsules_touch(&caps[i], &caps[j]))
    {
        return Some(Collision::SelfContact);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn segment_distance_known_cases() {
        let p = |x, y, z| Point3::new(x, y, z);
        // Parallel, offset by 1.
        assert!(
            (segment_distance(p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.), p(1., 1., 0.)) - 1.0)
                .abs()
                < 1e-12
        );
        // Crossing skew lines 2 apart.
        assert!(
            (segment_distance(p(-1., 0., 0.), p(1., 0., 0.), p(0., -1., 2.), p(0., 1., 2.)) - 2.0)
                .abs()
                < 1e-12
        );
        // Closest points at the endpoints.
        let d = segment_distance(p(0., 0., 0.), p(1., 0., 0.), p(2., 1., 0.), p(3., 1., 0.));
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
        // Degenerate segments are points.
        assert!(
            (segment_distance(p(0., 0., 0.), p(0., 0., 0.), p(0., 3., 4.), p(0., 3., 4.)) - 5.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn ready_pose_is_free_and_folded_poses_are_not() {
        let cfg = Config::embedded().unwrap();
        assert_eq!(check(&cfg.arm, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), None);
        // Shoulder forward 90 and elbow down 110: the forearm and tool reach the floor.
        assert_eq!(
            check(&cfg.arm, &[0.0, 90.0, 110.0, 0.0, 30.0, 0.0]),
            Some(Collision::Floor)
        );
        // Folding the forearm back onto the base column.
        assert_eq!(
            check(&cfg.arm, &[0.0, 20.0, -160.0, 0.0, 0.0, 0.0]),
            Some(Collision::SelfContact)
        );
    }
}
