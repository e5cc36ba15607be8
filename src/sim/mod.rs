//! The simulator that stands in for the arm and its cameras everywhere
//! (demo, tests, CI): both camera views rendered from the true joint state,
//! with the exact silhouettes, and the motion profiles the arm moves with.

pub mod camera;
mod disturb;
mod footprint;
mod lab;
mod noise;
pub mod pinhole;
mod render;
pub mod scene;
pub mod trajectory;

pub use render::{RenderedPair, Renderer, Scratch};
