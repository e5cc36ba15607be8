//! The arm as the configuration's `[arm]` describes it: joints (limits,
//! speeds, fixed angles), which joints are learned, and the link geometry
//! the simulator and collision checks use. The arm is the domain every
//! other part works in, so its description lives here, below the
//! configuration that reads it.

use serde::Deserialize;

/// Joints an arm description may have (the A465 has six); every fixed-size
/// joint array in the program is this long.
pub const MAX_JOINTS: usize = 6;

/// `[arm]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Controller model name, e.g. "A465".
    pub model: String,
    /// Indices (into `joints`) of the joints the cameras learn, in the order
    /// datasets and angle vectors use.
    pub learned: Vec<usize>,
    /// Link lengths in metres.
    pub links: LinkLengths,
    /// Capsule radii in metres of the base column, upper arm, forearm, wrist/tool.
    pub radii_m: [f64; 4],
    /// All joints of the arm, from the waist outwards.
    pub joints: Vec<JointConfig>,
}

/// How far past a joint's hard limits an angle read from a file may lie.
pub const FILE_ANGLE_MARGIN_DEG: f64 = 10.0;

/// `[arm.links]`: the A465's serial chain (all in metres).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkLengths {
    /// Floor to shoulder axis.
    pub base_m: f64,
    /// Shoulder axis to elbow axis.
    pub upper_arm_m: f64,
    /// Elbow axis to wrist centre.
    pub forearm_m: f64,
    /// Wrist centre to tool tip.
    pub tool_m: f64,
}

/// `[[arm.joints]]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    pub name: String,
    /// Hard limits `[min, max]` in degrees: nothing ever commands outside.
    pub limits_deg: [f64; 2],
    /// The sub-range `[min, max]` datasets sample and models learn; defaults to the limits.
    #[serde(default)]
    pub learn_range_deg: Option<[f64; 2]>,
    pub max_speed_deg_s: f64,
    pub max_accel_deg_s2: f64,
    /// Angle held when the joint is not learned, in degrees.
    #[serde(default)]
    pub fixed_deg: f64,
}

impl JointConfig {
    /// The learned sub-range, or the limits where none is given.
    pub fn learn_range(&self) -> [f64; 2] {
        self.learn_range_deg.unwrap_or(self.limits_deg)
    }
}

impl ArmConfig {
    /// Joint configuration for all joints: the learned angles `q` placed into
    /// their slots, the others at their fixed angles.
    pub fn full_joints(&self, learned_deg: &[f64]) -> Vec<f64> {
        let mut all: Vec<f64> = self.joints.iter().map(|j| j.fixed_deg).collect();
        for (&slot, &angle) in self.learned.iter().zip(learned_deg) {
            all[slot] = angle;
        }
        all
    }

    /// The learned joints' configurations, in learned order.
    pub fn learned_joints(&self) -> impl Iterator<Item = &JointConfig> {
        self.learned.iter().map(|&i| &self.joints[i])
    }

    /// The range an angle of each learned joint read from a file (a dataset's
    /// labels, a model's nodes) may take: its hard limits widened by
    /// [`FILE_ANGLE_MARGIN_DEG`], room for a reading taken just past a limit
    /// but none for a value that would overflow the arithmetic downstream.
    pub fn file_angle_bounds(&self) -> Vec<[f64; 2]> {
        self.learned_joints()
            .map(|j| {
                [
                    j.limits_deg[0] - FILE_ANGLE_MARGIN_DEG,
                    j.limits_deg[1] + FILE_ANGLE_MARGIN_DEG,
                ]
            })
            .collect()
    }

    /// Whether learned angles `q` lie inside every learned joint's hard limits.
    pub fn within_limits(&self, learned_deg: &[f64]) -> bool {
        learned_deg.len() == self.learned.len()
            && self
                .learned_joints()
                .zip(learned_deg)
                .all(|(j, &a)| a.is_finite() && a >= j.limits_deg[0] && a <= j.limits_deg[1])
    }
}
