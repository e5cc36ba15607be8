//! The vision front end: from a raw frame pair to the feature vector `y`
//! that the learning code consumes.
//!
//! Stages, one file each: [`to_gray`] (gray, RGB8, YUYV and MJPEG frames to
//! gray), a background [`Subtractor`] per camera ([`Vibe`] or the
//! unencumbered [`RunningGaussian`]), the optional [`PostFilter`], the
//! area [`Downscaler`] (640x480 → 220x165), and two stages of
//! [`SparseProjection`] (each camera 36300 → 7175, concatenated 14350 →
//! 7175). [`Frontend`] owns them all for the two cameras, and the thread
//! camera 1's half runs on.

mod convert;
mod downscale;
mod error;
mod frontend;
mod gaussian;
mod iou;
mod mjpeg;
mod postfilter;
mod projection;
mod scan;
mod subtractor;
mod vibe;
mod worker;

pub use convert::to_gray;
pub use downscale::Downscaler;
pub use error::VisionError;
pub use frontend::{Frontend, StageTimes};
pub use gaussian::RunningGaussian;
pub use iou::iou;
pub use mjpeg::with_huffman_tables;
pub use postfilter::PostFilter;
pub use projection::{Layout, SparseProjection};
pub use subtractor::{Subtractor, build as build_subtractor};
pub use vibe::Vibe;

#[cfg(test)]
mod tests;
