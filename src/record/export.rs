//! `visroad dataset export`: a recording to the image-folder layout. Frames
//! are paired by timestamp (the same pairing as live capture) and labelled
//! with the learned joints from `/joints`, interpolated at each pair's time.

use std::path::Path;

use visroad_camera::pairing::{PairStats, Pairer};

use super::{ConvertError, Entry, JointTimeline, RecordError, RecordingReader};
use crate::config::Config;
use crate::dataset::DatasetWriter;

/// How to export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// Replace a dataset already in the output folder.
    pub overwrite: bool,
    /// Export what is readable from a truncated or corrupt file.
    pub salvage: bool,
    /// A pair is labelled only between joint readings at most this far apart.
    pub max_label_gap_ns: u64,
}

/// What an export did.
#[derive(Debug, Clone)]
pub struct ExportReport {
    pub pairs: usize,
    /// Pairs dropped because no joint readings bracket their time.
    pub unlabeled: usize,
    pub pairing: PairStats,
    /// The damage reading stopped at, when salvaging.
    pub damage: Option<String>,
}

/// Exports `rec` to the dataset folder `out`; `progress(done, total)` in bytes read.
pub fn export(
    rec: &Path,
    cfg: &Config,
    out: &Path,
    opts: &ExportOptions,
    progress: &dyn Fn(u64, u64),
) -> Result<ExportReport, ConvertError> {
    let mut damage = None;
    let content = |message: String| RecordError::Content {
        path: rec.to_path_buf(),
        message,
    };

    // Pass 1: every joint reading, so each pair can be labelled from both sides.
    let mut timeline = JointTimeline::default();
    let mut reader = RecordingReader::open(rec)?;
    loop {
        match reader.next_entry() {
            Ok(Some(Entry::Joints(s))) => timeline.push(s).map_err(content)?,
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) => {
                salvage(e, opts.salvage, &mut damage)?;
                break;
            }
        }
    }
    if timeline.is_empty() {
        return Err(
            content("has no /joints readings, so its frames cannot be labelled".into()).into(),
        );
    }
    let wanted: Vec<&str> = cfg.arm.learned_joints().map(|j| j.name.as_str()).collect();
    let columns = timeline.indices_of(&wanted).map_err(content)?;

    // Pass 2: frames, paired and labelled.
    let mut reader = RecordingReader::open(rec)?;
    let fps = reader.info().map_or(cfg.capture.fps, |i| i.fps);
    let mut pairer = Pairer::new(
        cfg.capture.pair_tolerance_ns(fps),
        ["cam0".into(), "cam1".into()],
    );
    let writer = DatasetWriter::create(out, opts.overwrite, false)?;
    let (width, height) = (cfg.cameras[0].width, cfg.cameras[0].height);
    let mut indices = Vec::new();
    let mut angles = Vec::new();
    let mut unlabeled = 0;
    let mut flush = |pairer: &mut Pairer| -> Result<(), ConvertError> {
        while let Some(pair) = pairer.pop() {
            let Some(all) = timeline.at(pair.t_ns(), opts.max_label_gap_ns) else {
                unlabeled += 1;
                continue;
            };
            let gray = |f: &visroad_camera::Frame| {
                if (f.width, f.height) != (width, height) {
                    return Err(ConvertError::from(content(format!(
                        "frames are {}x{}, but the config's cameras are {width}x{height}",
                        f.width, f.height
                    ))));
                }
                crate::vision::to_gray(f).map_err(|error| ConvertError::Vision {
                    path: rec.to_path_buf(),
                    error,
                })
            };
            let frames = [gray(&pair.frames[0])?, gray(&pair.frames[1])?];
            let index = indices.len() as u64;
            writer.write_pair(index, &frames, None)?;
            indices.push(index);
            angles.push(columns.iter().map(|&c| all[c]).collect());
        }
        Ok(())
    };
    loop {
        match reader.next_entry() {
            Ok(Some(Entry::Frame { cam, frame })) => {
                pairer
                    .push(cam, frame)
                    .map_err(|error| ConvertError::Frame {
                        path: rec.to_path_buf(),
                        error,
                    })?;
                flush(&mut pairer)?;
                let (done, total) = reader.progress();
                progress(done, total);
            }
            Ok(Some(Entry::Joints(_))) => {}
            Ok(None) => break,
            Err(e) => {
                salvage(e, opts.salvage, &mut damage)?;
                break;
            }
        }
    }
    pairer.end(0);
    pairer.end(1);
    flush(&mut pairer)?;
    let pairs = indices.len();
    if pairs == 0 {
        return Err(content(format!(
            "no frame pair could be labelled ({unlabeled} pairs outside the joint readings; pairing: {})",
            pairer.stats()
        ))
        .into());
    }
    writer.finish(indices, angles)?;
    Ok(ExportReport {
        pairs,
        unlabeled,
        pairing: pairer.stats().clone(),
        damage,
    })
}

/// Damage ends reading quietly when salvaging; anything else is an error.
fn salvage(e: RecordError, allowed: bool, damage: &mut Option<String>) -> Result<(), ConvertError> {
    if allowed && e.is_damage() {
        if damage.is_none() {
            tracing::warn!("{e}; exporting what was readable");
            *damage = Some(e.to_string());
        }
        Ok(())
    } else {
        Err(e.into())
    }
}
