//! `visroad dataset import`: an image-folder dataset to a recording, one
//! frame pair per frame period, with its labels on `/joints`, so datasets
//! play back through the same code as recordings.

use std::path::Path;

use visroad_camera::Frame;

use super::{ConvertError, RecordCounts, RecordingInfo, RecordingWriter};
use crate::config::Config;
use crate::dataset::Dataset;

/// Recorded time of the first imported pair (any positive start works).
const T0_NS: u64 = 1_000_000_000;

/// Writes the dataset in `dir` as the recording `out`, pairs `1/fps` apart;
/// `progress(done, total)` in pairs.
pub fn import(
    dir: &Path,
    cfg: &Config,
    config_toml: &str,
    out: &Path,
    fps: f64,
    overwrite: bool,
    progress: &dyn Fn(u64, u64),
) -> Result<RecordCounts, ConvertError> {
    let ds = Dataset::open(dir, cfg)?;
    let info = RecordingInfo::new(
        config_toml,
        &format!("import {}", dir.display()),
        fps,
        [0, 1].map(|c| format!("dataset {}", dir.join(format!("cam{c}")).display())),
    );
    let mut writer = RecordingWriter::create(out, &cfg.record, &info, overwrite)?;
    let names: Vec<String> = cfg.arm.learned_joints().map(|j| j.name.clone()).collect();
    let period_ns = 1e9 / fps;
    for k in 0..ds.len() {
        let t_ns = T0_NS + (k as f64 * period_ns).round() as u64;
        let seq = ds.indices()[k];
        for cam in 0..2 {
            writer.write_frame(cam, &Frame::from_gray(seq, t_ns, &ds.frame(cam, k)?))?;
        }
        writer.write_joints(t_ns, &names, ds.angles(k))?;
        progress(k as u64 + 1, ds.len() as u64);
    }
    Ok(writer.finish()?)
}
