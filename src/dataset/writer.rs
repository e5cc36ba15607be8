//! Writing a dataset folder. Everything is written into a temporary
//! sibling (`NAME.visroad-partial`) that replaces the folder only once
//! `joints.csv` is written, so a killed run leaves the old dataset or
//! nothing, never a mix of two, and `--force` leaves no frame of what it
//! replaced. Frames may be written from several threads in any order.

use std::path::{Path, PathBuf};

use visroad_camera::GrayImage;

use super::joints_csv::{self, Labels};
use super::{DatasetError, JOINTS_CSV, background_path, frame_path, mask_path};
use crate::imageio::{self, FileFormat, ImageFile};

/// The names a dataset folder holds; a folder with anything else is not
/// replaced, so `--force` pointed at the wrong folder deletes nothing.
const DATASET_ENTRIES: &[&str] = &[
    "cam0",
    "cam1",
    "masks",
    "background",
    JOINTS_CSV,
    "joints.csv.tmp",
    // `dataset export`'s per-pair label uncertainty.
    "labels_sigma.csv",
    ".visroad-cache",
    KEPT_RECORDING,
];

/// The recording `visroad collect` exports a dataset from, in the dataset's
/// own folder: carried over when the dataset is rewritten, never deleted.
pub const KEPT_RECORDING: &str = "recording.mcap";

/// Creates the folder layout and writes frames, masks, backgrounds, labels.
pub struct DatasetWriter {
    /// Where the dataset ends up.
    root: PathBuf,
    /// Where it is written until [`DatasetWriter::finish`].
    staging: PathBuf,
    /// How frames and backgrounds are stored (masks are always PNG: lossless).
    frames: FileFormat,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Refuses `root` when it holds a dataset and not `overwrite`, or holds
/// anything a dataset does not.
fn check_replaceable(root: &Path, overwrite: bool) -> Result<(), DatasetError> {
    if root.join(JOINTS_CSV).exists() && !overwrite {
        return Err(DatasetError::Mismatch {
            path: root.to_path_buf(),
            message: "already holds a dataset; choose another --out or pass --force".into(),
        });
    }
    let entries = match std::fs::read_dir(root) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(root)(e)),
    };
    for e in entries {
        let name = e.map_err(io(root))?.file_name();
        if !DATASET_ENTRIES.iter().any(|d| name == *d) {
            return Err(DatasetError::Mismatch {
                path: root.to_path_buf(),
                message: format!(
                    "holds {:?}, which is not part of a dataset; choose an empty or new --out",
                    name
                ),
            });
        }
    }
    Ok(())
}

impl DatasetWriter {
    /// Prepares a dataset for `root` in its temporary sibling. Refuses a
    /// folder that already holds a dataset unless `overwrite`, so no
    /// recording is lost by accident, and one that holds other files.
    /// `with_masks` creates the `masks/` folders (a dataset without them has none).
    pub fn create(root: &Path, overwrite: bool, with_masks: bool) -> Result<Self, DatasetError> {
        check_replaceable(root, overwrite)?;
        let name = root.file_name().ok_or_else(|| DatasetError::Mismatch {
            path: root.to_path_buf(),
            message: "names no folder; give --out a folder name".into(),
        })?;
        let mut staging_name = name.to_os_string();
        staging_name.push(".visroad-partial");
        let staging = root.with_file_name(staging_name);
        // What a killed run left behind.
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
        }
        let subs: &[&str] = if with_masks {
            &["cam0", "cam1", "masks/cam0", "masks/cam1"]
        } else {
            &["cam0", "cam1"]
        };
        for sub in subs {
            let dir = staging.join(sub);
            std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        }
        Ok(Self {
            root: root.to_path_buf(),
            staging,
            frames: FileFormat::Png,
        })
    }

    /// Stores frames and backgrounds as `format` (PNG unless told).
    pub fn frames_as(mut self, format: FileFormat) -> Self {
        self.frames = format;
        self
    }

    /// Where the dataset ends up once finished.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Where the dataset's files go until [`DatasetWriter::finish`]: a
    /// caller's own files of the dataset are written here too.
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Writes both frames of pair `index`, and their masks when given.
    pub fn write_pair(
        &self,
        index: u64,
        frames: &[impl ImageFile; 2],
        masks: Option<&[GrayImage; 2]>,
    ) -> Result<(), DatasetError> {
        let ext = self.frames.extension();
        for cam in 0..2 {
            let path = frame_path(&self.staging, cam, index).with_extension(ext);
            frames[cam].write_as(&path, self.frames)?;
            if let Some(m) = masks {
                imageio::write_gray(&mask_path(&self.staging, cam, index), &m[cam])?;
            }
        }
        Ok(())
    }

    /// Writes camera `cam`'s arm-free frame.
    pub fn write_background(&self, cam: usize, img: &impl ImageFile) -> Result<(), DatasetError> {
        let dir = self.staging.join("background");
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let path = background_path(&self.staging, cam).with_extension(self.frames.extension());
        Ok(img.write_as(&path, self.frames)?)
    }

    /// Writes `joints.csv`, completing the dataset, and puts it in place of
    /// whatever `root` held.
    pub fn finish(self, indices: Vec<u64>, angles: Vec<Vec<f64>>) -> Result<PathBuf, DatasetError> {
        let text = joints_csv::format(&Labels { indices, angles });
        let csv = self.staging.join(JOINTS_CSV);
        std::fs::write(&csv, text).map_err(io(&csv))?;
        // Checked again: the folder may have gained files while this ran.
        check_replaceable(&self.root, true)?;
        let kept = self.root.join(KEPT_RECORDING);
        if kept.is_file() {
            let to = self.staging.join(KEPT_RECORDING);
            std::fs::rename(&kept, &to).map_err(io(&to))?;
        }
        match std::fs::remove_dir_all(&self.root) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&self.root)(e)),
        }
        std::fs::rename(&self.staging, &self.root).map_err(io(&self.root))?;
        Ok(self.root.join(JOINTS_CSV))
    }
}
