//! `visroad collect`: drives the arm through random configurations inside
//! the learned ranges and records both cameras, then writes a dataset
//! labelled from the controller's own `W2` readings. With `--sim`, the
//! simulated controller runs on a pseudo-terminal (paced at the baud rate)
//! and the cameras are the simulator rendering its joint state.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::Args;
use visroad_crs::Arm;

use super::dataset::{LabelArgs, LabelKind};
use super::devices::DeviceArgs;
use super::exit::BadInput;
use super::{Context, progress};
use visroad::config::seconds;
use visroad::record::collect::{CollectLabel, CollectOptions, Tour, collect};
use visroad::record::export::LabelMode;
use visroad::rig::cameras::QUEUE_FRAMES;

#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Output folder: the labelled dataset and its recording.mcap.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Random configurations to visit (the report: 135).
    #[arg(long, value_name = "N", default_value_t = 135)]
    configs: usize,
    #[command(flatten)]
    label: LabelArgs,
    /// Seconds the arm holds still at each configuration [default: dataset.dwell_s, at least 0.5].
    #[arg(long, value_name = "S", value_parser = |s: &str| seconds::HOLD.parse(s))]
    hold: Option<Duration>,
    /// Seed of the configurations [default: seeds.dataset].
    #[arg(long)]
    seed: Option<u64>,
    /// The simulated controller (on a pseudo-terminal, paced at the baud
    /// rate) and cameras instead of hardware. Needs nothing but the binary.
    #[arg(long, conflicts_with_all = ["cam0", "cam1", "port"])]
    sim: bool,
    /// Replace a dataset or recording already in --out.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

pub fn run(ctx: &Context, args: CollectArgs) -> anyhow::Result<()> {
    if args.configs == 0 || args.configs > 100_000 {
        return Err(BadInput(format!("--configs {}: expected 1 to 100000", args.configs)).into());
    }
    let hold = args
        .hold
        .unwrap_or(seconds::from_validated(ctx.config.dataset.dwell_s.max(0.5)));
    // The timing and the stillness tolerance are the controller's, known later.
    let label = match args.label.mode(LabelKind::Stationary, 0, 0.0)? {
        LabelMode::Stationary { .. } => CollectLabel::Stationary,
        LabelMode::Interpolated { max_sigma_deg, .. } => {
            CollectLabel::Interpolated { max_sigma_deg }
        }
    };
    let cfg = args.devices.apply(&ctx.config);
    // The simulated controller lives as long as the driver talking to it.
    let (mut arm, sim) = visroad::rig::open_arm(&cfg, args.sim)?;
    let info = arm.connect().context("connecting to the controller")?;
    let at = if args.sim {
        "the simulated controller"
    } else {
        &cfg.serial.port
    };
    visroad::rig::require_idle(&info, at)?;
    let opts = CollectOptions {
        targets: Tour::new(
            &cfg,
            args.seed.unwrap_or(cfg.seeds.dataset),
            &info.position.joints_deg,
        )
        .take(args.configs)
        .collect(),
        hold,
        label,
        overwrite: args.force,
        max_label_gap_ns: 1_000_000_000,
    };
    let (cams, source, fps) = visroad::rig::cameras(&cfg, sim.as_ref(), QUEUE_FRAMES)?;
    let bar = progress::bar(args.configs as u64, "collecting", ctx.quiet);
    let report = collect(
        &cfg,
        &ctx.config_text,
        source,
        fps,
        &args.out,
        &mut arm,
        cams,
        &opts,
        &|done| bar.set_position(done as u64),
    )
    .with_context(|| format!("collecting into {}", args.out.display()))?;
    bar.finish_and_clear();
    let e = &report.export;
    println!(
        "visited {} configurations; recorded {} + {} frames and {} W2 readings (latency {:.1} ms ± {:.1} ms) to {}",
        args.configs,
        report.frames[0],
        report.frames[1],
        report.readings,
        report.timing.latency_ns as f64 / 1e6,
        report.timing.uncertainty_ns as f64 / 1e6,
        report.recording.display()
    );
    println!(
        "wrote {} labelled pairs to {} ({} rejected by --label, {} outside the readings; {})",
        e.pairs,
        args.out.display(),
        e.rejected,
        e.unlabeled,
        e.pairing
    );
    Ok(())
}
