//! Simulator speed: one rendered frame pair (both 640x480 views, noise and
//! drift on) with a new arm configuration every frame.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::Config;
use visroad::dataset::synth::sample_free;
use visroad::sim::{Renderer, Scratch};

fn render_pair(c: &mut Criterion) {
    let cfg = Config::embedded().unwrap();
    let renderer = Renderer::new(&cfg);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let configs: Vec<Vec<f64>> = (0..256)
        .map(|_| cfg.arm.full_joints(&sample_free(&cfg, &mut rng)))
        .collect();
    let mut scratch = Scratch::default();
    let mut frame = 0u64;
    c.bench_function("sim_render_pair_640x480", |b| {
        b.iter(|| {
            let q = &configs[frame as usize % configs.len()];
            frame += 1;
            std::hint::black_box(renderer.render_with(q, frame, &mut scratch))
        })
    });
}

criterion_group!(benches, render_pair);
criterion_main!(benches);
