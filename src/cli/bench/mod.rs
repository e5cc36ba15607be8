//! `visroad bench ...`: speed measurements of each stage, as a person or a
//! script (`--json`) reads them. Figures are medians and 95th percentiles of
//! many repetitions.

mod daemon;
mod model;
mod obstacles;
mod plan;
mod plan_seen;
mod sim;
mod vision;

use clap::Subcommand;

use crate::cli::Context;

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Simulator rendering: frame pairs per second on one thread.
    Sim(sim::SimBenchArgs),
    /// Vision front end: subtraction, downscale, projection per frame pair on one thread.
    Vision(vision::VisionBenchArgs),
    /// Model file: load time (checksum included) and per-sample estimation cost.
    Model(model::ModelBenchArgs),
    /// Roadmap planning: graph build time, query p50/p95 without and with a visual obstacle.
    Plan(plan::PlanBenchArgs),
    /// The daemon's live obstacle update: cost per frame pair with the model's silhouettes.
    Obstacles(obstacles::ObstacleBenchArgs),
    /// The seen-region test: roadmap-node distance against the model's σ as predictors of estimate error.
    Seen(plan_seen::SeenBenchArgs),
    /// The daemon in sim mode: estimate latency, goal-to-first-command latency, peak RSS.
    Daemon(daemon::DaemonBenchArgs),
}

pub fn run(ctx: &Context, cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Sim(args) => sim::run(ctx, args),
        BenchCommand::Vision(args) => vision::run(ctx, args),
        BenchCommand::Model(args) => model::run(ctx, args),
        BenchCommand::Plan(args) => plan::run(ctx, args),
        BenchCommand::Obstacles(args) => obstacles::run(ctx, args),
        BenchCommand::Seen(args) => plan_seen::run(ctx, args),
        BenchCommand::Daemon(args) => daemon::run(ctx, args),
    }
}
