//! Collisions of the arm model with the floor, with itself and with boxes
//! in the scene: the checks that keep synthesized datasets and planned
//! paths physical, and the ground truth the visual obstacle test is
//! measured against.

use nalgebra::{Point3, Vector3};

use super::ArmConfig;
use super::{Capsule, forward};

/// An axis-aligned box in world coordinates, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
}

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

/// How far a configuration is from touching the floor and from touching
/// itself, clearance included: negative means in contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest height of a moving link's surface above the floor, less the clearance.
    pub floor_m: f64,
    /// Smallest gap between non-adjacent link surfaces, less the clearance.
    pub self_m: f64,
}

/// [`Margins`] of all joints `q_deg`.
pub fn margins(arm: &ArmConfig, q_deg: &[f64]) -> Margins {
    let caps = forward(arm, q_deg).capsules(&arm.radii_m);
    // The base column stands on the floor; every other link must clear it.
    let floor_m = caps[1..]
        .iter()
        .map(|c| c.a.z.min(c.b.z) - c.radius - CLEARANCE_M)
        .fold(f64::INFINITY, f64::min);
    // Adjacent links share a joint; only non-adjacent pairs can collide.
    let gap = |x: &Capsule, y: &Capsule| {
        segment_distance(x.a, x.b, y.a, y.b) - x.radius - y.radius - CLEARANCE_M
    };
    let self_m = [(0, 2), (0, 3), (1, 3)]
        .iter()
        .map(|&(i, j)| gap(&caps[i], &caps[j]))
        .fold(f64::INFINITY, f64::min);
    Margins { floor_m, self_m }
}

/// Upper bound on how far any point of a link axis moves per radian of any
/// joint: the longest reach from a joint axis (shoulder to tool tip; the
/// base column lies on the waist axis and never moves).
pub fn reach_m(arm: &ArmConfig) -> f64 {
    let l = &arm.links;
    l.upper_arm_m + l.forearm_m + l.tool_m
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
    margins(arm, q_deg).collision()
}

impl Margins {
    /// The contact these margins show, floor first.
    pub fn collision(&self) -> Option<Collision> {
        if self.floor_m < 0.0 {
            Some(Collision::Floor)
        } else if self.self_m < 0.0 {
            Some(Collision::SelfContact)
        } else {
            None
        }
    }
}

/// Distance from a point to an axis-aligned box (0 inside).
fn point_box_distance(p: &Point3<f64>, b: &Aabb) -> f64 {
    let d = Vector3::from_fn(|k, _| (b.min_m[k] - p[k]).max(p[k] - b.max_m[k]).max(0.0));
    d.norm()
}

/// Shortest distance between segment `a`-`b` and an axis-aligned box (0
/// when they meet). The squared distance along the segment is a sum of
/// per-axis quadratics that switch where the segment crosses a face plane;
/// between those crossings it is one quadratic, minimised in closed form.
pub fn segment_box_distance(a: Point3<f64>, b: Point3<f64>, bx: &Aabb) -> f64 {
    let d = b - a;
    let at = |t: f64| a + d * t;
    let mut cuts = vec![0.0, 1.0];
    for k in 0..3 {
        if d[k] != 0.0 {
            for plane in [bx.min_m[k], bx.max_m[k]] {
                let t = (plane - a[k]) / d[k];
                if t > 0.0 && t < 1.0 {
                    cuts.push(t);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut best = f64::INFINITY;
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let mid = at(0.5 * (t0 + t1));
        // On this piece each axis is below, inside or above the box throughout:
        // sum of (u_k - d_k t)^2 over the axes outside, = A t^2 + B t + C.
        let (mut qa, mut qb) = (0.0, 0.0);
        for k in 0..3 {
            let u = if mid[k] < bx.min_m[k] {
                bx.min_m[k] - a[k]
            } else if mid[k] > bx.max_m[k] {
                bx.max_m[k] - a[k]
            } else {
                continue;
            };
            qa += d[k] * d[k];
            qb -= 2.0 * u * d[k];
        }
        let t = if qa > 0.0 {
            (-qb / (2.0 * qa)).clamp(t0, t1)
        } else {
            0.5 * (t0 + t1)
        };
        best = best.min(point_box_distance(&at(t), bx));
    }
    best
}

/// Whether any link capsule of the arm at all joints `q_deg` penetrates the box.
pub fn touches_box(arm: &ArmConfig, q_deg: &[f64], bx: &Aabb) -> bool {
    forward(arm, q_deg)
        .capsules(&arm.radii_m)
        .iter()
        .any(|c| segment_box_distance(c.a, c.b, bx) < c.radius)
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

    #[test]
    fn margins_measure_the_distance_to_contact() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        // Upright: the upper arm's lower end is the shoulder, at base height.
        let m = margins(&cfg.arm, &[0.0; 6]);
        assert!((m.floor_m - (l.base_m - cfg.arm.radii_m[1] - CLEARANCE_M)).abs() < 1e-12);
        assert!(m.self_m > 0.0);
        // Lowering the arm shrinks the floor margin until it goes negative.
        let lower = |e: f64| margins(&cfg.arm, &[0.0, 90.0, e, 0.0, 30.0, 0.0]).floor_m;
        assert!(lower(0.0) > lower(40.0) && lower(40.0) > lower(100.0));
        assert!(lower(100.0) < 0.0);
    }

    #[test]
    fn segment_box_distance_known_cases() {
        let p = |x, y, z| Point3::new(x, y, z);
        let b = Aabb {
            min_m: [0.0, 0.0, 0.0],
            max_m: [1.0, 1.0, 1.0],
        };
        // Passing over the top face, 0.5 above.
        let d = segment_box_distance(p(-1.0, 0.5, 1.5), p(2.0, 0.5, 1.5), &b);
        assert!((d - 0.5).abs() < 1e-9, "{d}");
        // Piercing it.
        assert_eq!(
            segment_box_distance(p(-1.0, 0.5, 0.5), p(2.0, 0.5, 0.5), &b),
            0.0
        );
        // Nearest to an edge: the segment x = 2, z = 2, y from -5 to 5 is sqrt(2) from edge (1, *, 1).
        let d = segment_box_distance(p(2.0, -5.0, 2.0), p(2.0, 5.0, 2.0), &b);
        assert!((d - 2f64.sqrt()).abs() < 1e-9, "{d}");
        // Against dense sampling of random segments: never above the
        // sampled minimum, never below it by more than the sample spacing.
        let mut h = 0x2545_F491_4F6C_DD1Du64;
        let mut r = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 1.5
        };
        for _ in 0..200 {
            let (a, c) = (p(r(), r(), r()), p(r(), r(), r()));
            let exact = segment_box_distance(a, c, &b);
            let sampled = (0..=2000)
                .map(|i| point_box_distance(&(a + (c - a) * (i as f64 / 2000.0)), &b))
                .fold(f64::INFINITY, f64::min);
            assert!(exact <= sampled + 1e-12, "{exact} > {sampled}");
            assert!(exact >= sampled - (c - a).norm() / 2000.0 - 1e-12);
        }
        // Nearest at an endpoint, to a corner.
        let d = segment_box_distance(p(2.0, 2.0, 2.0), p(5.0, 5.0, 5.0), &b);
        assert!((d - 3f64.sqrt()).abs() < 1e-9, "{d}");
    }

    #[test]
    fn arm_touches_a_box_it_reaches_into() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let top = l.base_m + l.upper_arm_m + l.forearm_m + l.tool_m;
        let above = Aabb {
            min_m: [-0.1, -0.1, top - 0.05],
            max_m: [0.1, 0.1, top + 0.2],
        };
        assert!(touches_box(&cfg.arm, &[0.0; 6], &above));
        // Turning the waist to 90 with the shoulder forward swings the arm away from +x.
        let front = Aabb {
            min_m: [0.4, -0.1, 0.0],
            max_m: [0.6, 0.1, 0.6],
        };
        assert!(touches_box(
            &cfg.arm,
            &[0.0, 60.0, 0.0, 0.0, 0.0, 0.0],
            &front
        ));
        assert!(!touches_box(
            &cfg.arm,
            &[90.0, 60.0, 0.0, 0.0, 0.0, 0.0],
            &front
        ));
    }
}
