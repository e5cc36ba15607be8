//! Opening a dataset folder: labels parsed, every listed frame (PNG or
//! JPEG, gray or colour) checked for presence and size up front, so
//! training never fails half-way on a missing file.

use std::path::{Path, PathBuf};

use visroad_camera::{GrayImage, Picture};

use super::joints_csv::{self, Labels};
use super::{DatasetError, JOINTS_CSV, background_path, frame_path, mask_path};
use crate::config::Config;
use crate::imageio;

/// A validated dataset folder.
#[derive(Debug, Clone)]
pub struct Dataset {
    root: PathBuf,
    labels: Labels,
    width: u32,
    height: u32,
    has_masks: bool,
    has_background: bool,
}

impl Dataset {
    /// Opens and validates `root` against the configuration's learned joints
    /// and camera size.
    pub fn open(root: &Path, cfg: &Config) -> Result<Self, DatasetError> {
        if !root.is_dir() {
            return Err(DatasetError::Missing {
                path: root.to_path_buf(),
                what: "dataset folder".into(),
            });
        }
        let csv = root.join(JOINTS_CSV);
        let text = crate::input_file::read_to_string(&csv).map_err(|source| DatasetError::Io {
            path: csv.clone(),
            source,
        })?;
        let labels = joints_csv::parse(&csv, &text, &cfg.arm.file_angle_bounds())?;
        let (width, height) = (cfg.cameras[0].width, cfg.cameras[0].height);
        for cam in 0..2 {
            let dir = root.join(format!("cam{cam}"));
            if !dir.is_dir() {
                return Err(DatasetError::Missing {
                    path: dir,
                    what: "frame folder".into(),
                });
            }
            let listed = count_images(&dir)?;
            if listed != labels.indices.len() {
                return Err(DatasetError::Mismatch {
                    path: dir,
                    message: format!(
                        "{listed} PNG or JPEG frames, but {JOINTS_CSV} has {} rows",
                        labels.indices.len()
                    ),
                });
            }
        }
        let masks_dir = root.join("masks");
        let has_masks = masks_dir.is_dir();
        let has_background = root.join("background").is_dir();
        for &index in &labels.indices {
            for cam in 0..2 {
                check_size(
                    &resolve(frame_path(root, cam, index)),
                    width,
                    height,
                    "frame listed in joints.csv",
                )?;
                if has_masks {
                    check_size(
                        &mask_path(root, cam, index),
                        width,
                        height,
                        "mask of a listed frame",
                    )?;
                }
            }
        }
        if has_background {
            for cam in 0..2 {
                check_size(
                    &resolve(background_path(root, cam)),
                    width,
                    height,
                    "background frame",
                )?;
            }
        }
        Ok(Self {
            root: root.to_path_buf(),
            labels,
            width,
            height,
            has_masks,
            has_background,
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Number of frame pairs.
    pub fn len(&self) -> usize {
        self.labels.indices.len()
    }

    pub fn is_empty(&self) -> bool {
        self.labels.indices.is_empty()
    }

    /// Frame indices in file order.
    pub fn indices(&self) -> &[u64] {
        &self.labels.indices
    }

    /// Learned-joint angles of pair `k` (degrees).
    pub fn angles(&self, k: usize) -> &[f64] {
        &self.labels.angles[k]
    }

    pub fn has_masks(&self) -> bool {
        self.has_masks
    }

    pub fn has_background(&self) -> bool {
        self.has_background
    }

    /// Frame of camera `cam` of pair `k`, as gray.
    pub fn frame(&self, cam: usize, k: usize) -> Result<GrayImage, DatasetError> {
        Ok(self.picture(cam, k)?.to_gray())
    }

    /// Frame of camera `cam` of pair `k` as stored: gray or colour.
    pub fn picture(&self, cam: usize, k: usize) -> Result<Picture, DatasetError> {
        self.read_checked(&self.frame_file(cam, k))
    }

    /// The file of camera `cam`'s frame of pair `k` (PNG or JPEG, as stored).
    pub fn frame_file(&self, cam: usize, k: usize) -> PathBuf {
        resolve(frame_path(&self.root, cam, self.labels.indices[k]))
    }

    /// Ground-truth silhouette of camera `cam` of pair `k`, if the dataset has masks.
    pub fn mask(&self, cam: usize, k: usize) -> Result<Option<GrayImage>, DatasetError> {
        if !self.has_masks {
            return Ok(None);
        }
        self.read_checked(&mask_path(&self.root, cam, self.labels.indices[k]))
            .map(|m| Some(m.to_gray()))
    }

    /// Arm-free frame of camera `cam` as gray, if the dataset has one.
    pub fn background(&self, cam: usize) -> Result<Option<GrayImage>, DatasetError> {
        Ok(self.background_picture(cam)?.map(|p| p.to_gray()))
    }

    /// Arm-free frame of camera `cam` as stored, if the dataset has one.
    pub fn background_picture(&self, cam: usize) -> Result<Option<Picture>, DatasetError> {
        if !self.has_background {
            return Ok(None);
        }
        self.read_checked(&resolve(background_path(&self.root, cam)))
            .map(Some)
    }

    /// Both arm-free frames as stored, when the dataset has them.
    pub fn background_pair(&self) -> Result<Option<[Picture; 2]>, DatasetError> {
        Ok(
            match (self.background_picture(0)?, self.background_picture(1)?) {
                (Some(a), Some(b)) => Some([a, b]),
                _ => None,
            },
        )
    }

    /// Every file a pass of the vision front end over this dataset reads,
    /// in a fixed order: the backgrounds, then each pair's two frames (or,
    /// with `masks`, its two masks).
    pub fn feature_inputs(&self, masks: bool) -> Vec<PathBuf> {
        let mut paths = Vec::with_capacity(2 + 2 * self.len());
        if self.has_background {
            paths.extend((0..2).map(|cam| resolve(background_path(&self.root, cam))));
        }
        for &i in &self.labels.indices {
            for cam in 0..2 {
                paths.push(if masks {
                    mask_path(&self.root, cam, i)
                } else {
                    resolve(frame_path(&self.root, cam, i))
                });
            }
        }
        paths
    }

    fn read_checked(&self, path: &Path) -> Result<Picture, DatasetError> {
        let img = imageio::read_picture(path)?;
        if (img.width(), img.height()) != (self.width, self.height) {
            return Err(size_error(
                path,
                self.width,
                self.height,
                img.width(),
                img.height(),
            ));
        }
        Ok(img)
    }
}

fn size_error(path: &Path, ew: u32, eh: u32, aw: u32, ah: u32) -> DatasetError {
    DatasetError::Size {
        path: path.to_path_buf(),
        expected_w: ew,
        expected_h: eh,
        actual_w: aw,
        actual_h: ah,
    }
}

fn check_size(path: &Path, width: u32, height: u32, what: &str) -> Result<(), DatasetError> {
    if !path.is_file() {
        return Err(DatasetError::Missing {
            path: path.to_path_buf(),
            what: what.into(),
        });
    }
    let (w, h) = imageio::image_size(path)?;
    if (w, h) != (width, height) {
        return Err(size_error(path, width, height, w, h));
    }
    Ok(())
}

/// `path` (a `.png` name) or, when only that exists, the same name as
/// `.jpg` or `.jpeg`: frames and backgrounds may be stored either way.
fn resolve(path: PathBuf) -> PathBuf {
    if path.is_file() {
        return path;
    }
    ["jpg", "jpeg"]
        .into_iter()
        .map(|ext| path.with_extension(ext))
        .find(|p| p.is_file())
        .unwrap_or(path)
}

fn count_images(dir: &Path) -> Result<usize, DatasetError> {
    let entries = std::fs::read_dir(dir).map_err(|source| DatasetError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut n = 0;
    for e in entries {
        let e = e.map_err(|source| DatasetError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let path = e.path();
        if path.extension().is_some_and(|x| x == "png") || imageio::is_jpeg(&path) {
            n += 1;
        }
    }
    Ok(n)
}
