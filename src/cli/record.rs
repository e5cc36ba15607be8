//! `visroad record`: both cameras (or the simulator's two views) into an
//! MCAP recording until the duration is up or Ctrl-C, every frame as
//! captured (pairing happens on playback), with the controller's `W2`
//! readings as `/joints` when asked for (always with `--sim`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use visroad_camera::pairing::Interleave;
use visroad_camera::{CaptureThread, FrameSource, SeqTracker};
use visroad_crs::sim::SimController;
use visroad_crs::{Arm, CrsArm, SerialTransport};

use super::devices::DeviceArgs;
use super::exit::BadInput;
use super::{Context, progress};
use visroad::config::{Config, seconds};
use visroad::record::collect::{Motion, Tour, feed as feed_joints};
use visroad::record::{RecordingInfo, RecordingWriter};
use visroad::rig::cameras::QUEUE_FRAMES;

#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The recording to write (MCAP).
    #[arg(long, value_name = "REC.mcap")]
    out: PathBuf,
    /// Seconds to record [default: until Ctrl-C].
    #[arg(long, value_name = "S", value_parser = |s: &str| seconds::RECORDING.parse(s))]
    duration: Option<Duration>,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
    /// Also record the controller's W2 readings as /joints, record.joints_hz
    /// times a second, from serial.port (giving --port turns this on). The
    /// arm is only read, never moved.
    #[arg(long)]
    joints: bool,
    /// Record the simulator instead of hardware: its two views of the
    /// simulated arm touring random free configurations (seeds.dataset),
    /// /joints from the simulated controller's W2. Needs nothing but the binary.
    #[arg(long, conflicts_with_all = ["cam0", "cam1", "port", "joints"])]
    sim: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

/// The controller whose `W2` feeds `/joints`, and what moves the arm meanwhile.
struct JointsFeed {
    arm: CrsArm<SerialTransport>,
    motion: Motion,
}

/// Set by the first Ctrl-C or SIGTERM, so the file is finished; a second
/// one exits at once.
pub(super) fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    ctrlc::set_handler(move || {
        if set.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("stopping (Ctrl-C or SIGTERM again to exit at once)");
    })
    .context("installing the Ctrl-C handler")?;
    Ok(flag)
}

pub fn run(ctx: &Context, args: RecordArgs) -> anyhow::Result<()> {
    if args.out.exists() && !args.force {
        return Err(BadInput(format!(
            "{} already exists; choose another --out or pass --force",
            args.out.display()
        ))
        .into());
    }
    let cfg = args.devices.apply(&ctx.config);
    let stop = stop_flag()?;
    let session = if args.sim {
        sim_session(&cfg)?
    } else {
        hardware_session(&cfg, args.joints || args.devices.port.port.is_some())?
    };
    record(ctx, &args, &cfg, session, &stop)
}

/// What one recording reads from.
struct Session {
    /// `v4l2` or `sim`, for the metadata record.
    source: &'static str,
    fps: f64,
    cams: [CaptureThread; 2],
    feed: Option<JointsFeed>,
    /// The simulated controller, alive as long as the driver talking to it.
    _sim: Option<SimController>,
}

/// The simulator's views of the simulated arm on its tour.
fn sim_session(cfg: &Config) -> anyhow::Result<Session> {
    let (mut arm, controller) = visroad::rig::crs::sim_arm(cfg)?;
    let info = arm
        .connect()
        .context("connecting to the simulated controller")?;
    let motion = Motion::Tour {
        tour: Box::new(Tour::new(cfg, cfg.seeds.dataset, &info.position.joints_deg)),
        hold: seconds::from_validated(cfg.dataset.dwell_s.max(0.5)),
    };
    let (cams, source, fps) = visroad::rig::cameras(cfg, Some(&controller), QUEUE_FRAMES)?;
    Ok(Session {
        source,
        fps,
        cams,
        feed: Some(JointsFeed { arm, motion }),
        _sim: Some(controller),
    })
}

/// The configured cameras and, when `joints`, the controller on `serial.port`.
fn hardware_session(cfg: &Config, joints: bool) -> anyhow::Result<Session> {
    let feed = if joints {
        let mut arm = visroad::rig::crs::open_arm(cfg)?;
        arm.connect()
            .with_context(|| format!("connecting to the controller on {}", cfg.serial.port))?;
        let period = seconds::from_validated(1.0 / cfg.record.joints_hz);
        Some(JointsFeed {
            arm,
            motion: Motion::Watch { period },
        })
    } else {
        None
    };
    let (cams, source, fps) = visroad::rig::cameras(cfg, None, QUEUE_FRAMES)?;
    Ok(Session {
        source,
        fps,
        cams,
        feed,
        _sim: None,
    })
}

fn record(
    ctx: &Context,
    args: &RecordArgs,
    cfg: &Config,
    session: Session,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let Session {
        source,
        fps,
        cams: [mut cam0, mut cam1],
        feed,
        _sim,
    } = session;
    // Both cameras deliver their first frame on opening: its format goes in the metadata.
    let first = [cam0.next_frame()?, cam1.next_frame()?];
    let describe = |cam: usize| {
        let name = cam_name(cfg, source, cam);
        match &first[cam] {
            Some(f) => format!("{name}: {:?} {}x{}", f.format, f.width, f.height),
            None => name,
        }
    };
    let info = RecordingInfo::new(&ctx.config_text, source, fps, [describe(0), describe(1)]);
    let mut writer = RecordingWriter::create(&args.out, &cfg.record, &info, args.force)?;
    // Stamped no later than the first frame, so the cameras are placed from the start.
    let t0 = first.iter().flatten().map(|f| f.t_ns).min();
    writer.write_cameras(
        t0.unwrap_or_else(visroad_camera::clock::monotonic_ns),
        &cfg.cameras,
    )?;
    let mut seq = [SeqTracker::default(), SeqTracker::default()];
    let started = Instant::now();
    let until = args.duration;
    let bar = progress::spinner("recording", ctx.quiet);
    for (cam, f) in first.into_iter().enumerate() {
        if let Some(f) = f {
            seq[cam].observe(&cam_name(cfg, source, cam), &f)?;
            writer.write_frame(cam, &f)?;
        }
    }
    let names: Vec<String> = cfg.arm.joints.iter().map(|j| j.name.clone()).collect();
    let feed_stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel();
    let recorded = std::thread::scope(|s| -> anyhow::Result<()> {
        let feeder = feed.map(|JointsFeed { mut arm, motion }| {
            let halt = arm.halt_signal();
            let (names, feed_stop) = (&names, &feed_stop);
            let baud = cfg.serial.baud;
            let thread =
                s.spawn(move || feed_joints(&mut arm, motion, baud, names, &tx, feed_stop));
            (thread, halt)
        });
        let stoppers = [cam0.stopper(), cam1.stopper()];
        let mut input = Interleave::new(&mut cam0, &mut cam1);
        let captured = (|| -> anyhow::Result<()> {
            while !stop.load(Ordering::Relaxed) && until.is_none_or(|d| started.elapsed() < d) {
                while let Ok(j) = rx.try_recv() {
                    writer.write_joints(j.t_ns, &j.names, &j.deg)?;
                }
                match input.next_frame()? {
                    Some((cam, Some(f))) => {
                        seq[cam].observe(input.name(cam), &f)?;
                        writer.write_frame(cam, &f)?;
                        let n = writer.counts().frames;
                        if (n[0] + n[1]) % 30 == 0 {
                            bar.set_message(format!("cam0 {} cam1 {} frames", n[0], n[1]));
                        }
                    }
                    Some((cam, None)) => {
                        anyhow::bail!(
                            "camera {cam} ({}) stopped delivering frames",
                            input.name(cam)
                        )
                    }
                    None => break,
                }
                if feeder.as_ref().is_some_and(|(t, _)| t.is_finished()) {
                    break;
                }
            }
            // Frames captured but still queued (a writer behind the cameras
            // holds up to the queue's depth) belong to the recording too.
            for s in &stoppers {
                s.stop();
            }
            while let Some((cam, frame)) = input.next_frame()? {
                if let Some(f) = frame {
                    seq[cam].observe(input.name(cam), &f)?;
                    writer.write_frame(cam, &f)?;
                }
            }
            Ok(())
        })();
        if let Some((thread, halt)) = feeder {
            feed_stop.store(true, Ordering::SeqCst);
            halt.raise();
            thread
                .join()
                .expect("W2 thread panicked")
                .with_context(|| format!("reading the controller on {}", cam_port(cfg, source)))?;
        }
        captured
    });
    bar.finish_and_clear();
    for j in rx.try_iter() {
        writer.write_joints(j.t_ns, &j.names, &j.deg)?;
    }
    let overruns = [cam0.overruns(), cam1.overruns()];
    let counts = writer
        .finish()
        .with_context(|| format!("finishing {}", args.out.display()))?;
    recorded?;
    let secs = started.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&args.out).map_or(0, |m| m.len());
    println!(
        "recorded {secs:.1} s to {}: cam0 {} frames ({} missing in the camera's sequence, {} dropped behind the writer), cam1 {} frames ({} missing, {} dropped), {} joint readings; {:.1} MB, {:.1} MB/s",
        args.out.display(),
        counts.frames[0],
        seq[0].dropped(),
        overruns[0],
        counts.frames[1],
        seq[1].dropped(),
        overruns[1],
        counts.joints,
        bytes as f64 / 1e6,
        bytes as f64 / 1e6 / secs.max(1e-9)
    );
    if overruns.iter().any(|&o| o > 0) {
        tracing::warn!(?overruns, "frames were dropped because writing fell behind");
    }
    Ok(())
}

fn cam_name(cfg: &Config, source: &str, cam: usize) -> String {
    if source == "sim" {
        format!("sim cam{cam}")
    } else {
        cfg.cameras[cam].device.clone()
    }
}

fn cam_port(cfg: &Config, source: &str) -> String {
    if source == "sim" {
        "the simulated controller".into()
    } else {
        cfg.serial.port.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn watching_reads_w2_at_the_configured_rate_until_stopped() {
        let cfg = Config::embedded().unwrap();
        let (mut arm, controller) = visroad::rig::crs::sim_arm(&cfg).unwrap();
        arm.connect().unwrap();
        let names: Vec<String> = cfg.arm.joints.iter().map(|j| j.name.clone()).collect();
        let (tx, rx) = mpsc::channel();
        let stop = AtomicBool::new(false);
        let period = Duration::from_millis(100);
        std::thread::scope(|s| {
            let feeder = s.spawn(|| {
                let watch = Motion::Watch { period };
                feed_joints(&mut arm, watch, cfg.serial.baud, &names, &tx, &stop)
            });
            std::thread::sleep(Duration::from_millis(1000));
            stop.store(true, Ordering::SeqCst);
            feeder.join().unwrap().unwrap();
        });
        let got: Vec<_> = rx.try_iter().collect();
        assert!(
            (8..=12).contains(&got.len()),
            "{} readings in 1 s",
            got.len()
        );
        let truth = controller.handle().joints_deg();
        for (a, b) in got.iter().zip(&got[1..]) {
            assert!(
                b.t_ns - a.t_ns >= 95_000_000,
                "readings closer than the period"
            );
        }
        for j in &got {
            assert_eq!(j.names, names);
            let err = j.deg.iter().zip(&truth).map(|(a, b)| (a - b).abs());
            assert!(err.fold(0.0, f64::max) < 0.01, "{:?} vs {truth:?}", j.deg);
        }
    }
}
