//! `visroad bench ...`: speed measurements of each stage, as a person or a
//! script (`--json`) reads them. Figures are medians and 95th percentiles of
//! many repetitions.

use clap::Subcommand;

use super::Context;
use super::{bench_daemon, bench_model, bench_plan, bench_sim, bench_vision};

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Simulator rendering: frame pairs per second on one thread.
    Sim(bench_sim::SimBenchArgs),
    /// Vision front end: subtraction, downscale, projection per frame pair on one thread.
    Vision(bench_vision::VisionBenchArgs),
    /// Model file: load time (checksum included) and per-sample estimation cost.
    Model(bench_model::ModelBenchArgs),
    /// Roadmap planning: graph build time, query p50/p95 without and with a visual obstacle.
    Plan(bench_plan::PlanBenchArgs),
    /// The daemon in sim mode: estimate latency, goal-to-first-command latency, peak RSS.
    Daemon(bench_daemon::DaemonBenchArgs),
}

pub fn run(ctx: &Context, cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Sim(args) => bench_sim::run(ctx, args),
        BenchCommand::Vision(args) => bench_vision::run(ctx, args),
        BenchCommand::Model(args) => bench_model::run(ctx, args),
        BenchCommand::Plan(args) => bench_plan::run(ctx, args),
        BenchCommand::Daemon(args) => bench_daemon::run(ctx, args),
    }
}

/// Median and 95th percentile (nearest rank) of `samples`, in the samples' unit.
pub fn p50_p95(samples: &mut [f64]) -> (f64, f64) {
    if samples.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    samples.sort_by(f64::total_cmp);
    let rank =
        |p: f64| samples[((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1];
    (rank(0.5), rank(0.95))
}

#[cfg(test)]
mod tests {
    use super::p50_p95;

    #[test]
    fn percentiles_by_nearest_rank() {
        let mut s: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(p50_p95(&mut s), (50.0, 95.0));
        assert_eq!(p50_p95(&mut [3.0]), (3.0, 3.0));
        assert!(p50_p95(&mut []).0.is_nan());
    }
}
