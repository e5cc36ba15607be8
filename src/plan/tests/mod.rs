//! Tests of whole queries: roadmaps built from simulated configurations,
//! obstacles in joint space and obstacles rendered by the simulator.

mod fixtures;
mod queries;
mod report_space;
mod seen_region;
mod serial;
mod sim_obstacle;
