//! `visroad dataset export`: a recording to the image-folder layout. Frames
//! are paired by timestamp (the same pairing as live capture) and labelled
//! with the learned joints from `/joints`, interpolated at each pair's time.

use std::path::Path;

use visroad_camera::pairing::{PairStats, Pairer};

use super::{ConvertError, Entry, JointTimeline, RecordError, RecordingReader};
use crate::config::Config;
use crate::dataset::DatasetWriter;

/// Which pairs get a label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LabelMode {
    /// Only pairs taken while the arm held still: the readings on both
    /// sides agree within `still_deg` on every joint.
    Stationary { still_deg: f64 },
    /// Every pair whose estimated label uncertainty (largest over the
    /// learned joints) is at most `max_sigma_deg`; `timing_ns` is how
    /// uncertain the readings' sample times are. Writes `labels_sigma.csv`.
    Interpolated { max_sigma_deg: f64, timing_ns: u64 },
}

/// Name of the per-pair label uncertainty file an interpolated export writes.
pub const LABELS_SIGMA_CSV: &str = "labels_sigma.csv";

/// How to export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    pub label: LabelMode,
    /// Replace a dataset already in the output folder.
    pub overwrite: bool,
    /// Export what is readable from a truncated or corrupt file.
    pub salvage: bool,
    /// A pair is labelled only between joint readings at most this far apart.
    pub max_label_gap_ns: u64,
}

/// One exported pair: where it came from and how sure its label is.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedPair {
    pub index: u64,
    pub seq: [u64; 2],
    pub t_ns: u64,
    /// Estimated uncertainty of each learned joint's label, degrees.
    pub sigma_deg: Vec<f64>,
}

/// What an export did.
#[derive(Debug, Clone)]
pub struct ExportReport {
    pub pairs: usize,
    /// Pairs dropped because no joint readings bracket their time.
    pub unlabeled: usize,
    /// Pairs dropped by the label mode (moving, or too uncertain).
    pub rejected: usize,
    pub exported: Vec<ExportedPair>,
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
    let fastest = cfg
        .arm
        .joints
        .iter()
        .map(|j| j.max_accel_deg_s2)
        .fold(0.0, f64::max);
    let accel_cap: Vec<f64> = timeline
        .names()
        .iter()
        .map(|n| {
            cfg.arm
                .joints
                .iter()
                .find(|j| &j.name == n)
                .map_or(fastest, |j| j.max_accel_deg_s2)
        })
        .collect();
    let (timing_ns, still_deg) = match opts.label {
        LabelMode::Stationary { still_deg } => (0, still_deg),
        LabelMode::Interpolated { timing_ns, .. } => (timing_ns, 0.0),
    };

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
    let mut rejected = 0;
    let mut exported = Vec::new();
    let mut flush = |pairer: &mut Pairer| -> Result<(), ConvertError> {
        while let Some(pair) = pairer.pop() {
            let Some(label) = timeline.label(
                pair.t_ns(),
                opts.max_label_gap_ns,
                &accel_cap,
                timing_ns,
                still_deg,
            ) else {
                unlabeled += 1;
                continue;
            };
            let sigma_deg: Vec<f64> = columns.iter().map(|&c| label.sigma_deg[c]).collect();
            let keep = match opts.label {
                LabelMode::Stationary { .. } => label.still,
                LabelMode::Interpolated { max_sigma_deg, .. } => {
                    sigma_deg.iter().all(|&s| s <= max_sigma_deg)
                }
            };
            if !keep {
                rejected += 1;
                continue;
            }
            // In the camera's own colour: a colour front end trained on
            // the export must see what it will see live.
            let picture = |f: &visroad_camera::Frame| {
                if (f.width, f.height) != (width, height) {
                    return Err(ConvertError::from(content(format!(
                        "frames are {}x{}, but the config's cameras are {width}x{height}",
                        f.width, f.height
                    ))));
                }
                crate::vision::to_picture(f).map_err(|error| ConvertError::Vision {
                    path: rec.to_path_buf(),
                    error,
                })
            };
            let frames = [picture(&pair.frames[0])?, picture(&pair.frames[1])?];
            let index = indices.len() as u64;
            writer.write_pair(index, &frames, None)?;
            indices.push(index);
            angles.push(columns.iter().map(|&c| label.deg[c]).collect());
            exported.push(ExportedPair {
                index,
                seq: [pair.frames[0].seq, pair.frames[1].seq],
                t_ns: pair.t_ns(),
                sigma_deg,
            });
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
            "no frame pair could be labelled ({unlabeled} pairs outside the joint readings, {rejected} rejected by the label mode; pairing: {})",
            pairer.stats()
        ))
        .into());
    }
    if matches!(opts.label, LabelMode::Interpolated { .. }) {
        write_sigma_csv(writer.staging(), &exported)?;
    }
    writer.finish(indices, angles)?;
    Ok(ExportReport {
        pairs,
        unlabeled,
        rejected,
        exported,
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

/// `labels_sigma.csv`: `index,j0_sigma_deg,...`, one row per exported pair.
fn write_sigma_csv(out: &Path, pairs: &[ExportedPair]) -> Result<(), ConvertError> {
    use std::fmt::Write as _;
    let n = pairs.first().map_or(0, |p| p.sigma_deg.len());
    let mut text = String::from("index");
    for k in 0..n {
        write!(text, ",j{k}_sigma_deg").expect("to a string");
    }
    text.push('\n');
    for p in pairs {
        write!(text, "{}", p.index).expect("to a string");
        for s in &p.sigma_deg {
            write!(text, ",{s:.6}").expect("to a string");
        }
        text.push('\n');
    }
    let path = out.join(LABELS_SIGMA_CSV);
    std::fs::write(&path, text).map_err(|error| {
        ConvertError::Dataset(crate::dataset::DatasetError::Io {
            path,
            source: error,
        })
    })
}
