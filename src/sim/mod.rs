//! The simulator that stands in for the arm and its cameras everywhere
//! (demo, tests, CI): both camera views rendered from the true joint state,
//! with the exact silhouettes. The simulated arm moves on the CRS driver's
//! motion profiles ([`visroad_crs::motion`]), the ones the planner times
//! waypoints with.

pub mod camera;
mod disturb;
mod footprint;
mod lab;
mod noise;
pub mod pinhole;
mod render;
pub mod scene;
mod shadow_tiles;

pub use render::{RenderedPair, Renderer, Scratch};
