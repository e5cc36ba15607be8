//! `visroad bench sim`: rendering speed of the simulator on one thread, with
//! noise on and a new configuration every frame (the dataset synthesizer's
//! and the closed loop's inner loop).

use std::time::Instant;

use clap::Args;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::cli::Context;
use crate::cli::stats::p50_p95;
use visroad::dataset::synth::sample_free;
use visroad::sim::{Renderer, Scratch};

#[derive(Debug, Args)]
pub struct SimBenchArgs {
    /// Frame pairs to render.
    #[arg(long, default_value_t = 500)]
    pairs: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: SimBenchArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let renderer = Renderer::new(cfg);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.dataset);
    let pairs = args.pairs.max(1);
    let configs: Vec<Vec<f64>> = (0..pairs)
        .map(|_| cfg.arm.full_joints(&sample_free(cfg, &mut rng)))
        .collect();
    let mut scratch = Scratch::default();
    let mut ms = Vec::with_capacity(pairs);
    for (k, q) in configs.iter().enumerate() {
        let t = Instant::now();
        std::hint::black_box(renderer.render_with(q, k as u64, &mut scratch));
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let (p50, p95) = p50_p95(&mut ms);
    let w = cfg.cameras[0].width;
    let h = cfg.cameras[0].height;
    if args.json {
        println!(
            "{{\"pairs\":{pairs},\"width\":{w},\"height\":{h},\"render_ms_p50\":{p50:.3},\"render_ms_p95\":{p95:.3},\"pairs_per_s\":{:.1},\"threads\":1}}",
            1e3 / p50
        );
    } else {
        println!("simulator: {pairs} frame pairs of {w}x{h}, noise on, one thread");
        println!(
            "  render  p50 {p50:.2} ms  p95 {p95:.2} ms  ({:.0} pairs/s at the median)",
            1e3 / p50
        );
    }
    Ok(())
}
