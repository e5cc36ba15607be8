//! Forward kinematics of the CRS A465 as the simulator and the collision
//! checks model it: a waist about the vertical axis, shoulder and elbow
//! pitching in the arm's plane, and a wrist (roll, pitch, roll) carrying the
//! tool. All angles 0 is the READY pose: the arm pointing straight up.
//!
//! Angles come in degrees (the program's interface unit); radians stay inside.

mod arm;
pub mod collision;

pub use arm::{ArmConfig, FILE_ANGLE_MARGIN_DEG, JointConfig, LinkLengths, MAX_JOINTS};

use nalgebra::{Point3, Rotation3, Vector3};

/// A line segment with a radius: how every link is modelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius: f64,
}

/// The links of the arm, from the base outwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    Base = 0,
    UpperArm = 1,
    Forearm = 2,
    Tool = 3,
}

impl Link {
    pub const ALL: [Link; 4] = [Link::Base, Link::UpperArm, Link::Forearm, Link::Tool];
}

/// Positions of the arm's joint centres in world coordinates (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPose {
    pub base: Point3<f64>,
    pub shoulder: Point3<f64>,
    pub elbow: Point3<f64>,
    pub wrist: Point3<f64>,
    pub tip: Point3<f64>,
}

/// Forward kinematics for all joints `q_deg` (at least 5: waist, shoulder,
/// elbow, wrist roll, wrist pitch; a 6th tool roll does not move any link).
pub fn forward(arm: &ArmConfig, q_deg: &[f64]) -> ArmPose {
    let q = |i: usize| q_deg.get(i).copied().unwrap_or(0.0).to_radians();
    let l = &arm.links;
    let up = Vector3::z();
    let waist = Rotation3::from_axis_angle(&Vector3::z_axis(), q(0));
    let pitch = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), a);
    let shoulder = Point3::new(0.0, 0.0, l.base_m);
    let r_upper = waist * pitch(q(1));
    let elbow = shoulder + r_upper * up * l.upper_arm_m;
    let r_fore = r_upper * pitch(q(2));
    let wrist = elbow + r_fore * up * l.forearm_m;
    let r_tool = r_fore * Rotation3::from_axis_angle(&Vector3::z_axis(), q(3)) * pitch(q(4));
    let tip = wrist + r_tool * up * l.tool_m;
    ArmPose {
        base: Point3::origin(),
        shoulder,
        elbow,
        wrist,
        tip,
    }
}

impl ArmPose {
    /// The link capsules, in [`Link::ALL`] order, with the configured radii.
    pub fn capsules(&self, radii_m: &[f64; 4]) -> [Capsule; 4] {
        let seg = |a, b, r| Capsule { a, b, radius: r };
        [
            seg(self.base, self.shoulder, radii_m[0]),
            seg(self.shoulder, self.elbow, radii_m[1]),
            seg(self.elbow, self.wrist, radii_m[2]),
            seg(self.wrist, self.tip, radii_m[3]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn close(a: Point3<f64>, b: [f64; 3]) -> bool {
        (a - Point3::from(b)).norm() < 1e-9
    }

    #[test]
    fn ready_pose_points_straight_up() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let p = forward(&cfg.arm, &[0.0; 6]);
        assert!(close(p.shoulder, [0.0, 0.0, l.base_m]));
        assert!(close(p.elbow, [0.0, 0.0, l.base_m + l.upper_arm_m]));
        assert!(close(
            p.tip,
            [0.0, 0.0, l.base_m + l.upper_arm_m + l.forearm_m + l.tool_m]
        ));
    }

    #[test]
    fn shoulder_ninety_lays_the_arm_along_x() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let p = forward(&cfg.arm, &[0.0, 90.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(close(p.elbow, [l.upper_arm_m, 0.0, l.base_m]));
        assert!(close(p.wrist, [l.upper_arm_m + l.forearm_m, 0.0, l.base_m]));
    }

    #[test]
    fn waist_turns_the_arm_plane() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let p = forward(&cfg.arm, &[90.0, 90.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(close(p.elbow, [0.0, l.upper_arm_m, l.base_m]));
    }

    #[test]
    fn elbow_bends_relative_to_the_upper_arm() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let p = forward(&cfg.arm, &[0.0, 0.0, 90.0, 0.0, 0.0, 0.0]);
        let e = l.base_m + l.upper_arm_m;
        assert!(close(p.wrist, [l.forearm_m, 0.0, e]));
        // Wrist pitch adds to the elbow's direction; wrist roll turns its plane.
        let p = forward(&cfg.arm, &[0.0, 0.0, 90.0, 0.0, -90.0, 0.0]);
        assert!(close(p.tip, [l.forearm_m, 0.0, e + l.tool_m]));
        let p = forward(&cfg.arm, &[0.0, 0.0, 0.0, 90.0, 90.0, 0.0]);
        assert!(close(p.tip, [0.0, l.tool_m, e + l.forearm_m]));
    }

    #[test]
    fn link_lengths_are_preserved_in_any_pose() {
        let cfg = Config::embedded().unwrap();
        let l = cfg.arm.links;
        let p = forward(&cfg.arm, &[33.0, -41.0, 72.0, 15.0, -60.0, 5.0]);
        assert!(((p.elbow - p.shoulder).norm() - l.upper_arm_m).abs() < 1e-12);
        assert!(((p.wrist - p.elbow).norm() - l.forearm_m).abs() < 1e-12);
        assert!(((p.tip - p.wrist).norm() - l.tool_m).abs() < 1e-12);
    }
}
