//! The image-folder dataset format: how users bring their own recordings and
//! what `visroad train` reads.
//!
//! ```text
//! DIR/cam0/000000.png  DIR/cam1/000000.png  ...   frames (8-bit gray or RGB PNG, or .jpg)
//! DIR/joints.csv                                    index,j0_deg,j1_deg,j2_deg[,...]
//! DIR/background/cam0.png  DIR/background/cam1.png  optional arm-free frames
//! DIR/masks/cam0/000000.png ...                     optional silhouettes (0/255)
//! ```
//! `index` is an integer whose `{:06}` form is the file stem; `j<k>_deg` is
//! the k-th learned joint of the configuration, in degrees.

pub mod coverage;
mod error;
mod joints_csv;
mod reader;
pub mod synth;
mod writer;

use std::path::{Path, PathBuf};

pub use error::DatasetError;
pub use reader::Dataset;
pub use writer::{DatasetWriter, KEPT_RECORDING};

/// Name of the labels file inside a dataset folder.
pub const JOINTS_CSV: &str = "joints.csv";

/// `DIR/cam{c}/{index:06}.png`
pub fn frame_path(root: &Path, cam: usize, index: u64) -> PathBuf {
    root.join(format!("cam{cam}"))
        .join(format!("{index:06}.png"))
}

/// `DIR/masks/cam{c}/{index:06}.png`
pub fn mask_path(root: &Path, cam: usize, index: u64) -> PathBuf {
    root.join("masks")
        .join(format!("cam{cam}"))
        .join(format!("{index:06}.png"))
}

/// `DIR/background/cam{c}.png`
pub fn background_path(root: &Path, cam: usize) -> PathBuf {
    root.join("background").join(format!("cam{cam}.png"))
}

#[cfg(test)]
mod tests;
