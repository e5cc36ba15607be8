//! `visroad dataset ...`: synthesize labelled datasets, and convert between
//! recordings and the image-folder layout.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand};

use super::Context;
use super::exit::BadInput;
use super::progress;
use visroad::dataset::Dataset;
use visroad::dataset::coverage::{PoseSet, coverage};
use visroad::dataset::synth::{self, Mode, SynthSpec};
use visroad::imageio::FileFormat;
use visroad::record::export::{self, ExportOptions, LabelMode};
use visroad::record::import;

#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Render a labelled dataset of the simulated arm (frames, masks, backgrounds, joints.csv).
    Synth(SynthArgs),
    /// Write a recording's frame pairs as an image-folder dataset, labelled
    /// from its /joints readings interpolated at each pair's time.
    Export(ExportArgs),
    /// Write an image-folder dataset as a recording (one pair per frame period).
    Import(ImportArgs),
    /// How far each pose of a test dataset is from the nearest pose of a
    /// training dataset (learned joints, degrees): how far a learned model
    /// must interpolate.
    Coverage(CoverageArgs),
}

#[derive(Debug, Args)]
pub struct CoverageArgs {
    /// The training dataset.
    #[arg(long, value_name = "DIR")]
    dataset: PathBuf,
    /// The dataset whose poses are looked up in it.
    #[arg(long, value_name = "DIR2")]
    against: PathBuf,
    /// Print JSON: {"mean_deg","median_deg","p90_deg","max_deg","n_train","n_test"}.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The recording (MCAP).
    #[arg(value_name = "REC.mcap")]
    recording: PathBuf,
    /// Output folder (an existing dataset there is kept unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Replace a dataset already in --out.
    #[arg(long)]
    force: bool,
    /// Export what is readable from a truncated or corrupt recording instead of failing.
    #[arg(long)]
    salvage: bool,
    /// Label a pair only between joint readings at most this far apart, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 250.0)]
    max_label_gap_ms: f64,
    #[command(flatten)]
    label: LabelArgs,
}

/// How frame pairs are labelled from joint readings (`export` and `collect`).
#[derive(Debug, Clone, Args)]
pub struct LabelArgs {
    /// `stationary`: only pairs taken while the arm held still; `interpolated`:
    /// also pairs taken while moving, dropped when the label's estimated
    /// uncertainty exceeds --max-sigma-deg (written to labels_sigma.csv)
    /// [default: `dataset export` interpolated, `collect` stationary].
    #[arg(long, value_enum)]
    pub label: Option<LabelKind>,
    /// Largest estimated label uncertainty kept in `interpolated` mode, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 0.3)]
    pub max_sigma_deg: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LabelKind {
    Stationary,
    Interpolated,
}

impl LabelArgs {
    /// The mode (`default` unless given), with the readings' timing
    /// uncertainty and the stillness tolerance.
    pub fn mode(
        &self,
        default: LabelKind,
        timing_ns: u64,
        still_deg: f64,
    ) -> anyhow::Result<LabelMode> {
        if !(self.max_sigma_deg > 0.0 && self.max_sigma_deg.is_finite()) {
            return Err(BadInput(format!(
                "--max-sigma-deg {}: expected a positive number of degrees",
                self.max_sigma_deg
            ))
            .into());
        }
        Ok(match self.label.unwrap_or(default) {
            LabelKind::Stationary => LabelMode::Stationary { still_deg },
            LabelKind::Interpolated => LabelMode::Interpolated {
                max_sigma_deg: self.max_sigma_deg,
                timing_ns,
            },
        })
    }
}

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The dataset folder.
    #[arg(value_name = "DIR")]
    dataset: PathBuf,
    /// The recording to write (MCAP).
    #[arg(long, value_name = "REC.mcap")]
    out: PathBuf,
    /// Frame rate the pairs are spaced at [default: capture.fps from the config].
    #[arg(long, value_name = "FPS")]
    fps: Option<f64>,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Output folder (created; an existing dataset there is kept unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Number of frame pairs.
    #[arg(long, value_name = "N")]
    n: usize,
    /// `sequence`: the arm moves between targets (chosen as `dataset.tour`
    /// says), filmed at the frame rate; `random`: independent uniform
    /// configurations.
    #[arg(long, value_enum, default_value = "sequence")]
    mode: Mode,
    /// Seed of the trajectory or samples [default: seeds.dataset from the config].
    #[arg(long)]
    seed: Option<u64>,
    /// Targets visited in sequence mode [default: N / dataset.frames_per_configuration].
    #[arg(long, value_name = "K")]
    configurations: Option<usize>,
    /// Store frames and backgrounds as JPEG at quality Q (1-100) instead of
    /// PNG: a lab-scene frame at 95 takes about a third of its PNG's disk,
    /// at 90 a sixth, with the compression artefacts a camera's MJPEG
    /// stream shows. Masks stay PNG.
    #[arg(long, value_name = "Q")]
    jpeg_quality: Option<u8>,
    /// Replace a dataset already in --out.
    #[arg(long)]
    force: bool,
}

pub fn run(ctx: &Context, cmd: DatasetCommand) -> anyhow::Result<()> {
    match cmd {
        DatasetCommand::Synth(args) => synth_cmd(ctx, args),
        DatasetCommand::Export(args) => export_cmd(ctx, args),
        DatasetCommand::Import(args) => import_cmd(ctx, args),
        DatasetCommand::Coverage(args) => coverage_cmd(ctx, args),
    }
}

fn synth_cmd(ctx: &Context, args: SynthArgs) -> anyhow::Result<()> {
    if args.n == 0 || args.n > 1_000_000 {
        return Err(BadInput(format!("--n {}: expected 1 to 1000000 frame pairs", args.n)).into());
    }
    if args.configurations == Some(0) {
        return Err(BadInput("--configurations 0: expected at least 1".into()).into());
    }
    let frames = match args.jpeg_quality {
        None => FileFormat::Png,
        Some(q @ 1..=100) => FileFormat::Jpeg(q),
        Some(q) => {
            return Err(BadInput(format!("--jpeg-quality {q}: expected 1 to 100")).into());
        }
    };
    let spec = SynthSpec {
        n: args.n,
        mode: args.mode,
        seed: args.seed.unwrap_or(ctx.config.seeds.dataset),
        configurations: args.configurations,
        frames,
    };
    let started = Instant::now();
    let bar = progress::bar(args.n as u64, "rendering", ctx.quiet);
    let report = synth::write(&ctx.config, &spec, &args.out, args.force, &|done| {
        bar.set_position(done as u64)
    })
    .with_context(|| format!("synthesizing a dataset into {}", args.out.display()))?;
    bar.finish_and_clear();
    tracing::debug!(
        frames = report.frames,
        configurations = report.configurations,
        seconds = format!("{:.1}", started.elapsed().as_secs_f64()),
        "dataset written"
    );
    println!(
        "wrote {} frame pairs ({} mode, {} configurations, seed {}) to {} in {:.1} s",
        report.frames,
        clap::ValueEnum::to_possible_value(&spec.mode)
            .map_or_else(String::new, |v| v.get_name().to_string()),
        report.configurations,
        spec.seed,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn coverage_cmd(ctx: &Context, args: CoverageArgs) -> anyhow::Result<()> {
    let dim = ctx.config.arm.learned.len();
    let poses = |dir: &PathBuf| -> anyhow::Result<PoseSet> {
        let ds = Dataset::open(dir, &ctx.config)
            .with_context(|| format!("opening dataset {}", dir.display()))?;
        Ok(PoseSet::from_poses(
            dim,
            (0..ds.len()).map(|k| ds.angles(k)),
        ))
    };
    let (train, test) = (poses(&args.dataset)?, poses(&args.against)?);
    let stats = coverage(&train, &test).ok_or_else(|| {
        BadInput(format!(
            "{} or {} holds no pairs: expected at least one in each",
            args.dataset.display(),
            args.against.display()
        ))
    })?;
    if args.json {
        let mut out = serde_json::to_value(stats)?;
        out["n_train"] = train.len().into();
        out["n_test"] = test.len().into();
        println!("{out}");
    } else {
        println!(
            "nearest training pose of {} test poses among {}: mean {:.2}°, median {:.2}°, 90th percentile {:.2}°, largest {:.2}°",
            test.len(),
            train.len(),
            stats.mean_deg,
            stats.median_deg,
            stats.p90_deg,
            stats.max_deg
        );
    }
    Ok(())
}

fn export_cmd(ctx: &Context, args: ExportArgs) -> anyhow::Result<()> {
    if !(args.max_label_gap_ms > 0.0 && args.max_label_gap_ms.is_finite()) {
        return Err(BadInput(format!(
            "--max-label-gap-ms {}: expected a positive number",
            args.max_label_gap_ms
        ))
        .into());
    }
    let opts = ExportOptions {
        // A recording says nothing of its readings' timing: taken as exact.
        label: args
            .label
            .mode(LabelKind::Interpolated, 0, ctx.config.crs.stable_deg)?,
        overwrite: args.force,
        salvage: args.salvage,
        max_label_gap_ns: (args.max_label_gap_ms * 1e6) as u64,
    };
    let size = std::fs::metadata(&args.recording).map_or(0, |m| m.len());
    let bar = progress::bar(size, "exporting", ctx.quiet);
    let report = export::export(
        &args.recording,
        &ctx.config,
        &args.out,
        &opts,
        &|done, _| bar.set_position(done),
    )
    .with_context(|| {
        format!(
            "exporting {} to {}",
            args.recording.display(),
            args.out.display()
        )
    })?;
    bar.finish_and_clear();
    tracing::info!(pairing = %report.pairing, "pairing");
    println!(
        "wrote {} labelled frame pairs to {} ({} pairs outside the joint readings and {} rejected by --label dropped; {})",
        report.pairs,
        args.out.display(),
        report.unlabeled,
        report.rejected,
        report.pairing
    );
    if let Some(d) = report.damage {
        println!("the recording is damaged; exported what was readable: {d}");
    }
    Ok(())
}

fn import_cmd(ctx: &Context, args: ImportArgs) -> anyhow::Result<()> {
    let fps = args.fps.unwrap_or(ctx.config.capture.fps);
    if let Err(m) = visroad::config::seconds::FRAME_RATE.period(fps) {
        return Err(BadInput(format!("--fps {fps}: {m}")).into());
    }
    let bar = progress::bar(0, "importing", ctx.quiet);
    let counts = import::import(
        &args.dataset,
        &ctx.config,
        &ctx.config_text,
        &args.out,
        fps,
        args.force,
        &|done, total| {
            bar.set_length(total);
            bar.set_position(done)
        },
    )
    .with_context(|| {
        format!(
            "importing {} to {}",
            args.dataset.display(),
            args.out.display()
        )
    })?;
    bar.finish_and_clear();
    println!(
        "wrote {} frame pairs and {} joint readings at {fps} fps to {}",
        counts.frames[0],
        counts.joints,
        args.out.display()
    );
    Ok(())
}
