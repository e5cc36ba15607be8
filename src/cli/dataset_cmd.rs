//! `visroad dataset ...`: synthesize labelled datasets.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand};

use super::Context;
use super::exit::BadInput;
use super::progress;
use crate::dataset::synth::{self, Mode, SynthSpec};

#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Render a labelled dataset of the simulated arm (frames, masks, backgrounds, joints.csv).
    Synth(SynthArgs),
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Output folder (created; an existing dataset there is kept unless --force).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Number of frame pairs.
    #[arg(long, value_name = "N")]
    n: usize,
    /// `sequence`: the arm moves between random targets, filmed at the frame
    /// rate; `random`: independent uniform configurations.
    #[arg(long, value_enum, default_value = "sequence")]
    mode: Mode,
    /// Seed of the trajectory or samples [default: seeds.dataset from the config].
    #[arg(long)]
    seed: Option<u64>,
    /// Targets visited in sequence mode [default: N / dataset.frames_per_configuration].
    #[arg(long, value_name = "K")]
    configurations: Option<usize>,
    /// Replace a dataset already in --out.
    #[arg(long)]
    force: bool,
}

pub fn run(ctx: &Context, cmd: DatasetCommand) -> anyhow::Result<()> {
    match cmd {
        DatasetCommand::Synth(args) => synth_cmd(ctx, args),
    }
}

fn synth_cmd(ctx: &Context, args: SynthArgs) -> anyhow::Result<()> {
    if args.n == 0 || args.n > 1_000_000 {
        return Err(BadInput(format!("--n {}: expected 1 to 1000000 frame pairs", args.n)).into());
    }
    if args.configurations == Some(0) {
        return Err(BadInput("--configurations 0: expected at least 1".into()).into());
    }
    let spec = SynthSpec {
        n: args.n,
        mode: args.mode,
        seed: args.seed.unwrap_or(ctx.config.seeds.dataset),
        configurations: args.configurations,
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
