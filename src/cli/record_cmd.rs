//! `visroad record`: both cameras into an MCAP recording until the duration
//! is up or Ctrl-C, every frame as captured (pairing happens on playback).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use visroad_camera::pairing::Interleave;
use visroad_camera::{CaptureThread, FrameSource, SeqTracker};

use super::Context;
use super::devices::DeviceArgs;
use super::exit::BadInput;
use super::progress;
use crate::record::live::open_cameras;
use crate::record::{RecordingInfo, RecordingWriter};

#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The recording to write (MCAP).
    #[arg(long, value_name = "REC.mcap")]
    out: PathBuf,
    /// Seconds to record [default: until Ctrl-C].
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

/// Set by the first Ctrl-C, so the file is finished; a second one exits at once.
pub(super) fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    ctrlc::set_handler(move || {
        if set.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("stopping (Ctrl-C again to exit at once)");
    })
    .context("installing the Ctrl-C handler")?;
    Ok(flag)
}

pub fn run(ctx: &Context, args: RecordArgs) -> anyhow::Result<()> {
    if let Some(d) = args.duration
        && !(d > 0.0 && d.is_finite())
    {
        return Err(BadInput(format!(
            "--duration {d}: expected a positive number of seconds"
        ))
        .into());
    }
    if args.out.exists() && !args.force {
        return Err(BadInput(format!(
            "{} already exists; choose another --out or pass --force",
            args.out.display()
        ))
        .into());
    }
    let cfg = args.devices.apply(&ctx.config);
    let stop = stop_flag()?;
    let [mut cam0, mut cam1] = open_cameras(&cfg)?;
    record(ctx, &args, &cfg, [&mut cam0, &mut cam1], &stop)
}

fn record(
    ctx: &Context,
    args: &RecordArgs,
    cfg: &crate::config::Config,
    cams: [&mut CaptureThread; 2],
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let [cam0, cam1] = cams;
    // Both cameras deliver their first frame on opening: its format goes in the metadata.
    let first = [cam0.next_frame()?, cam1.next_frame()?];
    let describe = |cam: usize| match &first[cam] {
        Some(f) => format!(
            "{}: {:?} {}x{}",
            cfg.cameras[cam].device, f.format, f.width, f.height
        ),
        None => cfg.cameras[cam].device.clone(),
    };
    let info = RecordingInfo::new(
        &ctx.config_text,
        "v4l2",
        cfg.capture.fps,
        [describe(0), describe(1)],
    );
    let mut writer = RecordingWriter::create(&args.out, &cfg.record, &info, args.force)?;
    let mut seq = [SeqTracker::default(), SeqTracker::default()];
    let started = Instant::now();
    let until = args.duration.map(Duration::from_secs_f64);
    let bar = progress::spinner("recording", ctx.quiet);
    for (cam, f) in first.into_iter().enumerate() {
        if let Some(f) = f {
            seq[cam].observe(&cfg.cameras[cam].device, &f)?;
            writer.write_frame(cam, &f)?;
        }
    }
    let mut input = Interleave::new(&mut *cam0, &mut *cam1);
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|d| started.elapsed() < d) {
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
    }
    bar.finish_and_clear();
    let overruns = [cam0.overruns(), cam1.overruns()];
    let counts = writer
        .finish()
        .with_context(|| format!("finishing {}", args.out.display()))?;
    let secs = started.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&args.out).map_or(0, |m| m.len());
    println!(
        "recorded {secs:.1} s to {}: cam0 {} frames ({} missing), cam1 {} frames ({} missing); {:.1} MB, {:.1} MB/s",
        args.out.display(),
        counts.frames[0],
        seq[0].dropped(),
        counts.frames[1],
        seq[1].dropped(),
        bytes as f64 / 1e6,
        bytes as f64 / 1e6 / secs.max(1e-9)
    );
    if overruns.iter().any(|&o| o > 0) {
        tracing::warn!(?overruns, "frames were dropped because writing fell behind");
    }
    Ok(())
}
