//! Roadmaps over seeded random free configurations of the embedded arm.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::config::Config;
use crate::dataset::synth::sample_free;
use crate::plan::{ExecutionModel, Polling, ReportPoints, Roadmap};

/// The embedded configuration with the report's node-to-cluster ratio (5)
/// for small roadmaps.
pub fn config(nodes: usize) -> Config {
    let mut cfg = Config::embedded().unwrap();
    cfg.plan.clusters = nodes / 5;
    cfg
}

pub fn random_configs(cfg: &Config, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n).map(|_| sample_free(cfg, &mut rng)).collect()
}

pub fn roadmap(cfg: &Config, configs: &[Vec<f64>]) -> Roadmap {
    Roadmap::build(
        &cfg.arm,
        &cfg.plan,
        cfg.seeds.kmeans,
        configs,
        ReportPoints::Joints,
    )
    .unwrap()
    .0
}

/// Waypoints at the driver's configured SPEED, seen done at once.
pub fn model(cfg: &Config) -> ExecutionModel {
    let polling = Polling {
        command_s: 0.0,
        poll_s: 0.0,
        read_s: 0.0,
        confirm_polls: 0,
    };
    ExecutionModel::new(&cfg.arm, cfg.crs.speed_percent as f64, polling)
}
