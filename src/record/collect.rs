//! `visroad collect`: the report's data collection, done by the program.
//! The arm is driven through random configurations on one thread while
//! both cameras are recorded on the others; the controller's own `W2`
//! readings go to `/joints` stamped with the instant the controller sampled
//! them (its reply's transfer time, measured at rest, taken off the time it
//! arrived), and the recording is exported to a labelled dataset.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::clock::monotonic_ns;
use visroad_camera::pairing::Interleave;
use visroad_camera::{CaptureThread, FrameError, FrameSource};
use visroad_crs::{Arm, ArmError, Progress, Waypoint};

use super::export::{ExportOptions, ExportReport, LabelMode, export};
use super::{ConvertError, JointSample, RecordError, RecordingInfo, RecordingWriter};
use crate::config::Config;
use crate::dataset::synth::{path_is_free, sample_free};

/// Name of the recording inside a collected dataset folder.
pub const RECORDING: &str = crate::dataset::KEPT_RECORDING;

/// What went wrong while collecting.
#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    #[error("arm: {0}")]
    Arm(#[from] ArmError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error(transparent)]
    Frame(#[from] FrameError),
    #[error(transparent)]
    Convert(#[from] ConvertError),
}

/// How to collect.
#[derive(Debug, Clone)]
pub struct CollectOptions {
    /// Full joint vectors (degrees) to visit, in order.
    pub targets: Vec<Vec<f64>>,
    /// How long the arm holds still at each target, recorded.
    pub hold: Duration,
    pub label: CollectLabel,
    pub overwrite: bool,
    pub max_label_gap_ns: u64,
}

/// The label mode before the readings' timing is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CollectLabel {
    Stationary,
    Interpolated { max_sigma_deg: f64 },
}

/// When the controller sampled a `W2` reading, relative to when its reply arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct W2Timing {
    /// From the sampling instant to the reply's arrival.
    pub latency_ns: u64,
    /// Spread of that latency at rest (half the range, plus a millisecond).
    pub uncertainty_ns: u64,
}

/// What a collection did.
#[derive(Debug, Clone)]
pub struct CollectReport {
    pub recording: PathBuf,
    pub frames: [u64; 2],
    pub readings: u64,
    pub timing: W2Timing,
    pub export: ExportReport,
}

/// Time from sending `W2` to the controller having all of it (`W2\r`).
fn command_ns(baud: u32) -> u64 {
    3 * 10 * 1_000_000_000 / u64::from(baud.max(1))
}

/// Measures the `W2` latency with the arm at rest; the readings are kept.
fn calibrate<A: Arm>(
    arm: &mut A,
    baud: u32,
    out: &mpsc::Sender<JointSample>,
    names: &[String],
) -> Result<W2Timing, ArmError> {
    let mut lat = Vec::new();
    for _ in 0..5 {
        let t0 = monotonic_ns();
        let p = arm.position()?;
        let t1 = monotonic_ns();
        let sampled = t0 + command_ns(baud);
        let _ = out.send(JointSample {
            t_ns: sampled,
            names: names.to_vec(),
            deg: p.joints_deg,
        });
        lat.push(t1.saturating_sub(sampled));
    }
    lat.sort_unstable();
    Ok(W2Timing {
        latency_ns: lat[lat.len() / 2],
        uncertainty_ns: (lat[lat.len() - 1] - lat[0]) / 2 + 1_000_000,
    })
}

/// Drives the arm through the targets, sending every reading with its
/// sampling time; returns the measured timing (once known) and the outcome.
fn drive<A: Arm>(
    arm: &mut A,
    opts: &CollectOptions,
    baud: u32,
    names: &[String],
    out: &mpsc::Sender<JointSample>,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
) -> (Option<W2Timing>, Result<(), ArmError>) {
    let timing = match calibrate(arm, baud, out, names) {
        Ok(t) => t,
        Err(e) => return (None, Err(e)),
    };
    (
        Some(timing),
        visit(
            arm,
            opts.targets.iter().cloned(),
            opts.hold,
            baud,
            names,
            out,
            stop,
            timing,
            progress,
        ),
    )
}

/// Every target in turn: the move, watched, then the hold, polled.
#[allow(clippy::too_many_arguments)]
fn visit<A: Arm>(
    arm: &mut A,
    targets: impl Iterator<Item = Vec<f64>>,
    hold: Duration,
    baud: u32,
    names: &[String],
    out: &mpsc::Sender<JointSample>,
    stop: &AtomicBool,
    timing: W2Timing,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(), ArmError> {
    let mut last = 0u64;
    let mut send = |t_ns: u64, deg: Vec<f64>| {
        if t_ns > last {
            last = t_ns;
            let _ = out.send(JointSample {
                t_ns,
                names: names.to_vec(),
                deg,
            });
        }
    };
    for (i, target) in targets.enumerate() {
        if stop.load(Ordering::Relaxed) {
            return Err(ArmError::HaltRequested);
        }
        let mut polled = Vec::new();
        arm.stream(&[Waypoint::new(target)], &mut |p: Progress| {
            if let Progress::Polled { joints_deg, .. } = p {
                polled.push((monotonic_ns().saturating_sub(timing.latency_ns), joints_deg));
            }
        })?;
        for (t, q) in polled {
            send(t, q);
        }
        let held = Instant::now();
        poll_w2(arm, baud, Duration::ZERO, &mut send, &|| {
            held.elapsed() >= hold || stop.load(Ordering::Relaxed)
        })?;
        progress(i + 1);
    }
    Ok(())
}

/// Reads `W2` until `done`, at most once per `period`, passing each reading
/// with the instant the controller sampled it.
fn poll_w2<A: Arm>(
    arm: &mut A,
    baud: u32,
    period: Duration,
    send: &mut dyn FnMut(u64, Vec<f64>),
    done: &dyn Fn() -> bool,
) -> Result<(), ArmError> {
    while !done() {
        let started = Instant::now();
        let t0 = monotonic_ns();
        let p = arm.position()?;
        send(t0 + command_ns(baud), p.joints_deg);
        if let Some(rest) = period.checked_sub(started.elapsed()) {
            std::thread::sleep(rest);
        }
    }
    Ok(())
}

/// What moves the arm while a recording's `/joints` are read.
#[derive(Debug, Clone)]
pub enum Motion {
    /// Nothing (a real arm is moved by hand or by the pendant): `W2` is
    /// only read, every `period`.
    Watch { period: Duration },
    /// The arm tours random free configurations, holding still `hold` at each.
    Tour { tour: Box<Tour>, hold: Duration },
}

/// Feeds a recording's `/joints` from the controller's `W2` readings,
/// stamped as [`collect`] stamps them, until `stop` is set; then halts any
/// move in flight and returns.
pub fn feed<A: Arm>(
    arm: &mut A,
    motion: Motion,
    baud: u32,
    names: &[String],
    out: &mpsc::Sender<JointSample>,
    stop: &AtomicBool,
) -> Result<(), ArmError> {
    let ended = match motion {
        Motion::Watch { period } => {
            let mut send = |t_ns, deg| {
                let _ = out.send(JointSample {
                    t_ns,
                    names: names.to_vec(),
                    deg,
                });
            };
            poll_w2(arm, baud, period, &mut send, &|| {
                stop.load(Ordering::Relaxed)
            })
        }
        Motion::Tour { tour, hold } => calibrate(arm, baud, out, names)
            .and_then(|t| visit(arm, tour, hold, baud, names, out, stop, t, &|_| {})),
    };
    match ended {
        Err(ArmError::HaltRequested) if stop.load(Ordering::Relaxed) => Ok(()),
        r => r,
    }
}

/// Random free configurations (full joint vectors), each reachable from the
/// last along a free path, without end.
#[derive(Debug, Clone)]
pub struct Tour {
    cfg: Config,
    rng: Xoshiro256PlusPlus,
    /// Learned-joint angles of the last configuration.
    at: Vec<f64>,
}

impl Tour {
    /// Starts from `from` (every axis, degrees), seeded by `seed`.
    pub fn new(cfg: &Config, seed: u64, from: &[f64]) -> Self {
        Self {
            cfg: cfg.clone(),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            at: cfg.arm.learned.iter().map(|&i| from[i]).collect(),
        }
    }
}

impl Iterator for Tour {
    type Item = Vec<f64>;

    fn next(&mut self) -> Option<Vec<f64>> {
        loop {
            let q = sample_free(&self.cfg, &mut self.rng);
            if path_is_free(&self.cfg, &self.at, &q) {
                let full = self.cfg.arm.full_joints(&q);
                self.at = q;
                return Some(full);
            }
        }
    }
}

/// Collects into `dir`: `dir/recording.mcap` and the labelled dataset.
#[allow(clippy::too_many_arguments)]
pub fn collect<A: Arm + Send>(
    cfg: &Config,
    config_text: &str,
    source: &str,
    fps: f64,
    dir: &Path,
    arm: &mut A,
    cams: [CaptureThread; 2],
    opts: &CollectOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<CollectReport, CollectError> {
    let recording = dir.join(RECORDING);
    let [mut cam0, mut cam1] = cams;
    let info = RecordingInfo::new(
        config_text,
        source,
        fps,
        [cam0.name().to_string(), cam1.name().to_string()],
    );
    let mut writer = RecordingWriter::create(&recording, &cfg.record, &info, opts.overwrite)?;
    writer.write_cameras(monotonic_ns(), &cfg.cameras)?;
    let names: Vec<String> = cfg.arm.joints.iter().map(|j| j.name.clone()).collect();
    let halt = arm.halt_signal();
    let stop = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel();
    let outcome = std::thread::scope(|s| -> Result<W2Timing, CollectError> {
        let driver = s.spawn(|| {
            let r = drive(arm, opts, cfg.serial.baud, &names, &tx, &stop, progress);
            done.store(true, Ordering::SeqCst);
            r
        });
        let mut input = Interleave::new(&mut cam0, &mut cam1);
        let recorded = (|| -> Result<(), CollectError> {
            while !done.load(Ordering::SeqCst) {
                while let Ok(j) = rx.try_recv() {
                    writer.write_joints(j.t_ns, &j.names, &j.deg)?;
                }
                match input.next_frame()? {
                    Some((cam, Some(f))) => writer.write_frame(cam, &f)?,
                    _ => {
                        return Err(FrameError::Source {
                            source_name: "cameras".into(),
                            message: "a camera stopped delivering frames".into(),
                        }
                        .into());
                    }
                }
            }
            Ok(())
        })();
        if recorded.is_err() {
            stop.store(true, Ordering::SeqCst);
            halt.raise();
        }
        let (timing, driven) = driver.join().expect("arm thread panicked");
        recorded?;
        driven?;
        Ok(timing.expect("measured before any move"))
    });
    // The cameras stop before the export, so they drop no frames meanwhile.
    drop((cam0, cam1));
    for j in rx.try_iter() {
        writer.write_joints(j.t_ns, &j.names, &j.deg)?;
    }
    let counts = writer.finish()?;
    let timing = outcome?;
    let label = match opts.label {
        CollectLabel::Stationary => LabelMode::Stationary {
            still_deg: cfg.crs.stable_deg,
        },
        CollectLabel::Interpolated { max_sigma_deg } => LabelMode::Interpolated {
            max_sigma_deg,
            timing_ns: timing.uncertainty_ns,
        },
    };
    let export = export(
        &recording,
        cfg,
        dir,
        &ExportOptions {
            label,
            overwrite: opts.overwrite,
            salvage: false,
            max_label_gap_ns: opts.max_label_gap_ns,
        },
        &|_, _| {},
    )?;
    Ok(CollectReport {
        recording,
        frames: counts.frames,
        readings: counts.joints,
        timing,
        export,
    })
}
