//! Roadmap planning: from a start and a goal configuration to waypoints the
//! arm can execute.
//!
//! - [`Roadmap`]: the training configurations as nodes, with two graphs —
//!   the report's complete directed graph weighted by k-means cluster ranks
//!   ([`report`], Dijkstra), and the default PRM-style kNN graph with
//!   collision-free edges ([`graph`], A*). Built once and serialised into the
//!   model file; it needs nothing from the model file itself.
//! - [`Planner`]: a roadmap with one query's obstacles applied — keep-out
//!   boxes in joint space and obstacles seen by the cameras ([`visual`]) —
//!   answering [`Planner::plan`] with shortcut, timed [`Waypoint`]s that
//!   stay in the region the cameras have seen ([`seen`]).
//! - [`PackedMask`]: a bit-packed downscaled obstacle silhouette, in the
//!   layout of the nodes' silhouettes the model file stores
//!   (`learn::Silhouettes`).

mod codec;
pub mod graph;
pub mod kdtree;
pub mod kmeans;
pub mod live;
mod mask;
mod par;
pub mod plots;
mod query;
pub mod report;
mod roadmap;
pub mod seen;
pub mod shortcut;
pub mod simulated;
pub mod timing;
pub mod validity;
pub mod visual;

pub use mask::{MaskError, PackedMask};
pub use query::{Endpoint, Obstacles, PathMetrics, Plan, PlanError, Planner, VisualInput};
pub use roadmap::{BuildStats, ReportPoints, Roadmap, RoadmapError};
pub use timing::{ExecutionModel, Polling, Waypoint};
pub use validity::{Blocker, Sampling};
pub use visual::{VisualObstacle, explaining_node};

/// Model-file section tag of the roadmap ([`Roadmap::to_bytes`]).
pub const ROADMAP_TAG: [u8; 4] = *b"ROAD";

#[cfg(test)]
mod tests;
