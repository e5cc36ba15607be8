//! How the roadmap is built and queried: which graph, its neighbours and
//! metric, the collision-check resolution, waypoint spacing and obstacles.
//! (The speed waypoints are executed at is the CRS driver's, `[crs]`.)

use serde::Deserialize;

use super::validate::{Violation, count_within, fail, number_within};

/// Which roadmap a query searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum GraphKind {
    /// PRM-style k-nearest-neighbour graph with collision-free edges, A*.
    Knn,
    /// The report's complete directed graph with k-means rank weights, Dijkstra.
    Report,
}

impl GraphKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Knn => "knn",
            Self::Report => "report",
        }
    }
}

/// What the report graph's k-means and rank weights measure distance on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReportSpace {
    /// The nodes' weighted joint angles (`plan.joint_weights`).
    #[default]
    Joints,
    /// The training pairs' image vectors as the model reads them (their
    /// coordinates in the model's PCA basis): what the report's text says
    /// it measured proximity on.
    Image,
}

impl ReportSpace {
    pub fn name(self) -> &'static str {
        match self {
            Self::Joints => "joints",
            Self::Image => "image",
        }
    }
}

/// Neighbours of the kNN graph and candidates of a connection: work per node.
pub const MAX_NEIGHBOURS: usize = 1_000;
/// Clusters of the report graph, whose edge table holds `clusters²` entries.
pub const MAX_CLUSTERS: usize = 4_096;
/// Lloyd iterations of its k-means.
pub const MAX_ITERATIONS: usize = 100_000;
/// `plan.check_step_deg`: samples per degree of every checked segment.
pub const CHECK_STEP_DEG: [f64; 2] = [0.05, 30.0];
/// `plan.max_step_deg`: a path's waypoints per degree, so its length in memory.
pub const MAX_STEP_DEG: [f64; 2] = [0.1, 180.0];
/// `plan.joint_weights`: a weighted distance must stay far from overflow.
pub const JOINT_WEIGHT: [f64; 2] = [1e-3, 1e3];

/// `plan.seen_radius_deg`: from a fraction of the finest check step to
/// farther than any two configurations lie apart (which turns the test off).
pub const SEEN_RADIUS_DEG: [f64; 2] = [0.1, 1e4];

/// `plan.shortcut_deviation_deg`: from shortcuts along straight stretches
/// only to any shortcut (the seen test still applies).
pub const SHORTCUT_DEVIATION_DEG: [f64; 2] = [0.0, 1e4];

/// `[plan]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanConfig {
    /// The graph queries search unless told otherwise.
    pub graph: GraphKind,
    /// k of the kNN graph: neighbours each node is linked to.
    pub neighbours: usize,
    /// Neighbours nearer than this (weighted degrees) are redundant and not
    /// linked, so repeated configurations do not use up the k slots.
    pub min_separation_deg: f64,
    /// Per learned joint weight of the joint-space metric (distance =
    /// sqrt(sum (w_j * dq_j)^2)).
    pub joint_weights: Vec<f64>,
    /// k of the report graph's k-means (729 in the report).
    pub clusters: usize,
    /// What the report graph clusters and ranks: joint angles or the
    /// training image vectors. Read where the roadmap is built (`train`);
    /// absent from the configuration stored in older models, hence the default.
    #[serde(default)]
    pub report_space: ReportSpace,
    /// Cap on Lloyd iterations; k-means stops earlier when no assignment changes.
    pub kmeans_max_iterations: usize,
    /// Largest joint step between collision-check samples along a segment.
    pub check_step_deg: f64,
    /// Largest step of any joint between consecutive waypoints.
    pub max_step_deg: f64,
    /// Dilation of obstacle silhouettes, in 220x165 cells.
    pub obstacle_margin_cells: u32,
    /// Nearest roadmap nodes tried when connecting a start or goal.
    pub connect_candidates: usize,
    /// A configuration within this weighted distance of a roadmap node (a
    /// filmed configuration) is seen; plans keep every sample inside.
    pub seen_radius_deg: f64,
    /// A shortcut keeps within this weighted distance of the stretch of
    /// the roadmap path (the filmed configurations) it replaces.
    pub shortcut_deviation_deg: f64,
    /// Regions of joint space the arm must never enter.
    #[serde(default)]
    pub keep_out: Vec<KeepOutBox>,
}

/// `[[plan.keep_out]]`: a box in learned-joint space (degrees).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeepOutBox {
    pub min_deg: Vec<f64>,
    pub max_deg: Vec<f64>,
}

impl KeepOutBox {
    /// Whether `q` lies inside the (closed) box.
    pub fn contains(&self, q: &[f64]) -> bool {
        q.iter()
            .zip(self.min_deg.iter().zip(&self.max_deg))
            .all(|(&v, (&lo, &hi))| v >= lo && v <= hi)
    }

    /// Whether the straight segment `a`→`b` touches the box (slab test, exact).
    pub fn meets_segment(&self, a: &[f64], b: &[f64]) -> bool {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for j in 0..a.len() {
            let (lo, hi) = (self.min_deg[j], self.max_deg[j]);
            let d = b[j] - a[j];
            if d == 0.0 {
                if a[j] < lo || a[j] > hi {
                    return false;
                }
                continue;
            }
            let (mut u, mut v) = ((lo - a[j]) / d, (hi - a[j]) / d);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = t0.max(u);
            t1 = t1.min(v);
            if t0 > t1 {
                return false;
            }
        }
        true
    }
}

impl PlanConfig {
    /// Checks ranges and that per-joint lists have one entry per learned joint.
    pub(super) fn validate(&self, n_learned: usize) -> Result<(), Violation> {
        count_within("plan.neighbours", self.neighbours, 1..=MAX_NEIGHBOURS)?;
        if !(self.min_separation_deg >= 0.0 && self.min_separation_deg.is_finite()) {
            return fail(
                "plan.min_separation_deg",
                format!("must be zero or positive, got {}", self.min_separation_deg),
            );
        }
        if self.joint_weights.len() != n_learned {
            return fail(
                "plan.joint_weights",
                format!(
                    "expected one weight per learned joint ({n_learned}), got {}",
                    self.joint_weights.len()
                ),
            );
        }
        for &w in &self.joint_weights {
            let [lo, hi] = JOINT_WEIGHT;
            number_within("plan.joint_weights", w, lo, hi, "")?;
        }
        count_within("plan.clusters", self.clusters, 1..=MAX_CLUSTERS)?;
        count_within(
            "plan.kmeans_max_iterations",
            self.kmeans_max_iterations,
            1..=MAX_ITERATIONS,
        )?;
        let [lo, hi] = CHECK_STEP_DEG;
        number_within(
            "plan.check_step_deg",
            self.check_step_deg,
            lo,
            hi,
            " degrees",
        )?;
        let [lo, hi] = MAX_STEP_DEG;
        number_within("plan.max_step_deg", self.max_step_deg, lo, hi, " degrees")?;
        if self.obstacle_margin_cells > 64 {
            return fail(
                "plan.obstacle_margin_cells",
                format!("must be at most 64, got {}", self.obstacle_margin_cells),
            );
        }
        count_within(
            "plan.connect_candidates",
            self.connect_candidates,
            1..=MAX_NEIGHBOURS,
        )?;
        let [lo, hi] = SEEN_RADIUS_DEG;
        number_within(
            "plan.seen_radius_deg",
            self.seen_radius_deg,
            lo,
            hi,
            " degrees",
        )?;
        let [lo, hi] = SHORTCUT_DEVIATION_DEG;
        number_within(
            "plan.shortcut_deviation_deg",
            self.shortcut_deviation_deg,
            lo,
            hi,
            " degrees",
        )?;
        for (i, b) in self.keep_out.iter().enumerate() {
            let key = format!("plan.keep_out[{i}].min_deg");
            if b.min_deg.len() != n_learned || b.max_deg.len() != n_learned {
                return fail(
                    key,
                    format!("min_deg and max_deg need one angle per learned joint ({n_learned})"),
                );
            }
            let ordered = b
                .min_deg
                .iter()
                .zip(&b.max_deg)
                .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo <= hi);
            if !ordered {
                return fail(
                    key,
                    format!(
                        "min_deg {:?} must be finite and not above max_deg {:?}",
                        b.min_deg, b.max_deg
                    ),
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> KeepOutBox {
        KeepOutBox {
            min_deg: vec![0.0, 0.0],
            max_deg: vec![1.0, 1.0],
        }
    }

    #[test]
    fn segment_box_slab_test() {
        let b = unit_box();
        assert!(b.contains(&[0.5, 1.0]));
        assert!(!b.contains(&[0.5, 1.01]));
        // Through the middle, grazing a corner, and passing beside.
        assert!(b.meets_segment(&[-1.0, 0.5], &[2.0, 0.5]));
        assert!(b.meets_segment(&[0.0, 2.0], &[2.0, 0.0]));
        assert!(!b.meets_segment(&[0.0, 2.1], &[2.1, 0.0]));
        // Stops short, axis-parallel outside.
        assert!(!b.meets_segment(&[-2.0, 0.5], &[-0.1, 0.5]));
        assert!(!b.meets_segment(&[1.5, -1.0], &[1.5, 3.0]));
        // Wholly inside.
        assert!(b.meets_segment(&[0.2, 0.2], &[0.3, 0.4]));
    }
}
