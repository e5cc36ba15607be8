//! The vision front end: from a raw frame pair to the feature vector `y`
//! that the learning code consumes.
//!
//! Stages, one file each: conversion of any [`FrameInput`] (gray, RGB8,
//! YUYV and MJPEG frames; gray or colour images) to [`Planes`] in
//! `vision.color`, per-camera gain compensation (`gain`), a background
//! [`Subtractor`] per camera ([`Vibe`] or the unencumbered
//! [`RunningGaussian`], both with the `shadow` test), the optional
//! [`PostFilter`], each view's [`ViewHealth`], the
//! area [`Downscaler`] (640x480 → 220x165), and two stages of
//! [`SparseProjection`] (each camera 36300 → 7175, concatenated 14350 →
//! 7175). [`Frontend`] owns them all for the two cameras, and the thread
//! camera 1's half runs on.

mod convert;
mod downscale;
mod error;
mod frontend;
mod gain;
mod gaussian;
mod health;
mod huge_pages;
mod iou;
mod mjpeg;
mod planes;
mod postfilter;
mod projection;
mod scan;
mod shadow;
mod subtractor;
mod vibe;
mod worker;

pub use convert::{FrameInput, to_gray, to_picture, to_planes};
pub use downscale::Downscaler;
pub use error::VisionError;
pub use frontend::{Frontend, StageTimes};
pub use gaussian::RunningGaussian;
pub use health::{DisturbanceReason, HealthMonitor, ViewHealth};
pub use iou::iou;
pub use mjpeg::with_huffman_tables;
pub use planes::Planes;
pub use postfilter::PostFilter;
pub use projection::{Layout, SparseProjection};
pub use subtractor::{Subtractor, build as build_subtractor};
pub use vibe::Vibe;

#[cfg(test)]
mod tests;
