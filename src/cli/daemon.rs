//! `visroad daemon`: the online daemon. Live (the configured cameras and
//! serial port), `--sim` (the simulated controller on a pty and the
//! simulator's cameras rendering its true state: the whole closed loop on
//! any machine) or `--dry-run` (recorded video, goals from a CSV, the
//! simulated controller commanded but not followed by the video).

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use super::Context;
use super::devices::DeviceArgs;
use visroad::daemon::dry_run::{self, DryRunOptions};
use visroad::daemon::notify::Notifier;
use visroad::daemon::recorder::Recording;
use visroad::daemon::run::{Daemon, Signals, load_model};
use visroad::rig::Rig;

#[derive(Debug, Args)]
#[command(
    after_help = "Stops on SIGTERM or SIGINT: halts the arm, answers the goal in flight, \
exits 0. Under systemd (Type=notify) it sends READY=1 once the model is loaded and both cameras \
stream, and WATCHDOG=1 only while every thread's heartbeat is fresh."
)]
pub struct DaemonArgs {
    /// Trained model file [default: daemon.model from the config].
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// The simulated controller (pty) and cameras instead of hardware.
    #[arg(long, conflicts_with = "dry_run")]
    sim: bool,
    /// Run the pipeline on a recording with goals from a CSV; write a log.
    #[arg(long, requires_all = ["recording", "goals", "out"])]
    dry_run: bool,
    /// The recording a dry run plays (MCAP, `visroad record`).
    #[arg(long, value_name = "REC.mcap", requires = "dry_run")]
    recording: Option<PathBuf>,
    /// Goals of a dry run, one a line: `t_s,A,B,C` (seconds from the
    /// recording's first pair, learned joint angles in degrees) or
    /// `t_s,CAM0.png,CAM1.png` (an image pair, paths relative to the CSV).
    #[arg(long, value_name = "G.csv", requires = "dry_run")]
    goals: Option<PathBuf>,
    /// The dry run's log (JSON lines).
    #[arg(long, value_name = "LOG", requires = "dry_run")]
    out: Option<PathBuf>,
    /// Record the cameras, every estimate and the serial traffic to MCAP.
    #[arg(long, value_name = "REC.mcap", conflicts_with = "dry_run")]
    record: Option<PathBuf>,
    /// Replace an existing --record file.
    #[arg(long, requires = "record")]
    force: bool,
    /// Serve the live view (Foxglove WebSocket) on HOST:PORT [default:
    /// live.address from the config; empty there means none].
    #[arg(long, value_name = "HOST:PORT", conflicts_with = "dry_run")]
    live: Option<String>,
    /// Join ROS 2 (DDS domain ros2.domain_id): joint states and estimates
    /// out, JointTrajectory goals in [default: ros2.enabled from the config].
    #[arg(long, conflicts_with = "dry_run")]
    ros2: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

pub fn run(ctx: &Context, args: DaemonArgs) -> anyhow::Result<()> {
    let mut cfg = args.devices.apply(&ctx.config);
    if let Some(addr) = &args.live {
        cfg.live.address = addr.clone();
    }
    cfg.ros2.enabled |= args.ros2;
    let model_path = args
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from(&cfg.daemon.model));
    let planning = load_model(&model_path)?;
    if args.dry_run {
        let opts = DryRunOptions {
            recording: args.recording.expect("clap requires it"),
            goals: args.goals.expect("clap requires it"),
            out: args.out.expect("clap requires it"),
        };
        let summary = dry_run::run(&cfg, &planning, &opts)?;
        println!("{summary}");
        return Ok(());
    }
    let (source, fps) = if args.sim {
        ("sim", cfg.sim.fps)
    } else {
        ("v4l2", cfg.capture.fps)
    };
    let recording = args
        .record
        .as_ref()
        .map(|p| Recording::create(p, &cfg, &ctx.config_text, source, fps, args.force))
        .transpose()?;
    let tap = recording
        .as_ref()
        .map(|r| Box::new(r.recorder()) as Box<dyn visroad_crs::TapSink>);
    let open_rig = || {
        if args.sim {
            Rig::sim(&cfg, tap)
        } else {
            Rig::live(&cfg, tap)
        }
    };
    let daemon = Daemon::start(
        &cfg,
        planning,
        open_rig,
        Notifier::from_env(),
        Signals::Handle,
        recording,
    )
    .context("starting the daemon")?;
    eprintln!(
        "visroad daemon running (model {}, IPC domain `{}`); SIGTERM or Ctrl-C stops it",
        model_path.display(),
        cfg.daemon.ipc_prefix
    );
    if let Some(addr) = daemon.live_addr() {
        eprintln!("live view: ws://{addr} (Foxglove: Open connection, Foxglove WebSocket)");
    }
    // Giving up on a fault that did not clear exits non-zero: systemd restarts us.
    daemon.wait().context("the daemon gave up")?;
    eprintln!("visroad daemon stopped");
    Ok(())
}
