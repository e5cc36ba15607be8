//! `visroad bench seen`: which test of "seen" tells where the model's
//! estimate can be trusted — the distance to the nearest roadmap node
//! (`plan.seen_radius_deg`) or the model's own σ (`daemon.max_goal_sigma_deg`).
//! Random free configurations are rendered in the model's simulated scene
//! and estimated; each test is scored by how well it ranks the estimates'
//! errors (Spearman ρ) and by the errors of what it accepts and refuses.

use std::path::PathBuf;

use clap::Args;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::cli::Context;
use crate::cli::stats::p50_p95;
use visroad::bundle::load;
use visroad::dataset::synth::sample_free;
use visroad::plan::simulated::predict_rendered;

#[derive(Debug, Args)]
pub struct SeenBenchArgs {
    /// Trained model file (`visroad train --out`), trained on simulated data.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Random free configurations rendered and estimated.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(10..=100_000))]
    n: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Spearman's rank correlation of `x` and `y` (no ties expected: continuous values).
fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let ranks = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        for (rank, &i) in idx.iter().enumerate() {
            r[i] = rank as f64;
        }
        r
    };
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let mean = (n - 1.0) / 2.0;
    let cov: f64 = rx
        .iter()
        .zip(&ry)
        .map(|(a, b)| (a - mean) * (b - mean))
        .sum();
    let var: f64 = rx.iter().map(|a| (a - mean).powi(2)).sum();
    cov / var
}

/// What a test accepts and refuses: the accepted share and the p95 error of each side.
fn split(errors: &[f64], accepted: impl Fn(usize) -> bool) -> serde_json::Value {
    let (mut yes, mut no): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for (i, &e) in errors.iter().enumerate() {
        if accepted(i) { &mut yes } else { &mut no }.push(e);
    }
    serde_json::json!({
        "accepted": yes.len() as f64 / errors.len() as f64,
        "accepted_error_p95_deg": p50_p95(&mut yes).1,
        "refused_error_p95_deg": p50_p95(&mut no).1,
    })
}

pub fn run(ctx: &Context, args: SeenBenchArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let planning = load(&args.model)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.dataset ^ 0x5eed);
    let configs: Vec<Vec<f64>> = (0..args.n).map(|_| sample_free(cfg, &mut rng)).collect();
    let predictions = predict_rendered(&planning.model_cfg, &planning.model, &configs)?;
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let errors: Vec<f64> = predictions
        .iter()
        .zip(&configs)
        .map(|(p, q)| {
            let e: Vec<f64> = p.mean.iter().zip(q).map(|(m, t)| (m - t).abs()).collect();
            worst(&e)
        })
        .collect();
    let sigma: Vec<f64> = predictions.iter().map(|p| worst(&p.sigma)).collect();
    let distance: Vec<f64> = configs
        .iter()
        .map(|q| planning.roadmap.node_distance(q))
        .collect();
    let (radius, max_sigma) = (cfg.plan.seen_radius_deg, cfg.daemon.max_goal_sigma_deg);
    let v = serde_json::json!({
        "n": args.n,
        "nodes": planning.roadmap.len(),
        "spearman_node_distance_error": spearman(&distance, &errors),
        "spearman_sigma_error": spearman(&sigma, &errors),
        "node_distance": split(&errors, |i| distance[i] <= radius),
        "sigma": split(&errors, |i| sigma[i] <= max_sigma),
        "seen_radius_deg": radius,
        "max_goal_sigma_deg": max_sigma,
        "error_p50_deg": p50_p95(&mut errors.clone()).0,
    });
    if args.json {
        println!("{v}");
    } else {
        println!("{}", serde_json::to_string_pretty(&v)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::spearman;

    #[test]
    fn spearman_is_one_for_a_monotone_relation_and_minus_one_reversed() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert!((spearman(&x, &[1.0, 4.0, 9.0, 16.0, 25.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&x, &[5.0, 3.0, 2.0, 1.0, 0.0]) + 1.0).abs() < 1e-12);
    }
}
