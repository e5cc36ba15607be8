//! Writing a dataset folder. Frames may be written from several threads in
//! any order; the labels file is written last, through a temporary name, so
//! a folder with `joints.csv` is always complete.

use std::path::{Path, PathBuf};

use visroad_camera::GrayImage;

use super::joints_csv::{self, Labels};
use super::{DatasetError, JOINTS_CSV, background_path, frame_path, mask_path};
use crate::imageio::{self, PngImage};

/// Creates the folder layout and writes frames, masks, backgrounds, labels.
pub struct DatasetWriter {
    root: PathBuf,
}

impl DatasetWriter {
    /// Creates `root` and its sub-folders. Refuses a folder that already
    /// holds a dataset unless `overwrite`, so no recording is lost by accident.
    /// `with_masks` creates the `masks/` folders (a dataset without them has none).
    pub fn create(root: &Path, overwrite: bool, with_masks: bool) -> Result<Self, DatasetError> {
        if root.join(JOINTS_CSV).exists() && !overwrite {
            return Err(DatasetError::Mismatch {
                path: root.to_path_buf(),
                message: "already holds a dataset; choose another --out or pass --force".into(),
            });
        }
        let subs: &[&str] = if with_masks {
            &["cam0", "cam1", "masks/cam0", "masks/cam1"]
        } else {
            &["cam0", "cam1"]
        };
        for sub in subs {
            let dir = root.join(sub);
            std::fs::create_dir_all(&dir)
                .map_err(|source| DatasetError::Io { path: dir, source })?;
        }
        if overwrite {
            let csv = root.join(JOINTS_CSV);
            if csv.exists() {
                std::fs::remove_file(&csv)
                    .map_err(|source| DatasetError::Io { path: csv, source })?;
            }
        }
        Ok(Self {
            root: root.to_path_buf(),
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Writes both frames of pair `index`, and their masks when given.
    pub fn write_pair(
        &self,
        index: u64,
        frames: &[impl PngImage; 2],
        masks: Option<&[GrayImage; 2]>,
    ) -> Result<(), DatasetError> {
        for cam in 0..2 {
            frames[cam].write_png(&frame_path(&self.root, cam, index))?;
            if let Some(m) = masks {
                imageio::write_gray(&mask_path(&self.root, cam, index), &m[cam])?;
            }
        }
        Ok(())
    }

    /// Writes camera `cam`'s arm-free frame.
    pub fn write_background(&self, cam: usize, img: &impl PngImage) -> Result<(), DatasetError> {
        let dir = self.root.join("background");
        std::fs::create_dir_all(&dir).map_err(|source| DatasetError::Io { path: dir, source })?;
        Ok(img.write_png(&background_path(&self.root, cam))?)
    }

    /// Writes `joints.csv`, completing the dataset.
    pub fn finish(self, indices: Vec<u64>, angles: Vec<Vec<f64>>) -> Result<PathBuf, DatasetError> {
        let text = joints_csv::format(&Labels { indices, angles });
        let tmp = self.root.join(format!("{JOINTS_CSV}.tmp"));
        let dst = self.root.join(JOINTS_CSV);
        std::fs::write(&tmp, text).map_err(|source| DatasetError::Io {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, &dst).map_err(|source| DatasetError::Io {
            path: dst.clone(),
            source,
        })?;
        Ok(dst)
    }
}
