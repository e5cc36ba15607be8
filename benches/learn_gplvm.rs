//! The back-constrained GPLVM's out-of-sample mapping at the report's size:
//! one `transform` (kernel regression over 3645 training inputs of
//! `learn.gplvm.bc_dims` basis coordinates to `learn.gplvm.dims` latent
//! dimensions, plus its linear part), the per-frame cost the daemon pays
//! after the basis projection.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::Config;
use visroad::learn::Points;
use visroad::learn::gplvm::backconstraint::BackConstraint;

fn random(n: usize, d: usize, rng: &mut Xoshiro256PlusPlus) -> Points {
    Points::new(
        n,
        d,
        (0..n * d).map(|_| rng.random_range(-1.0..1.0)).collect(),
    )
}

fn transform(c: &mut Criterion) {
    let cfg = Config::embedded().unwrap();
    let g = &cfg.learn.gplvm;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let inputs = random(3645, g.bc_dims, &mut rng);
    // Width of the order of the inputs' spread, so every kernel value counts
    // (no far neighbours skipped): the worst case.
    let map = BackConstraint {
        inputs,
        gamma: 0.5 / g.bc_dims as f64,
        weights: random(3645, g.dims, &mut rng),
        linear: random(g.bc_dims, g.dims, &mut rng),
    };
    let query: Vec<f64> = (0..cfg.learn.basis_dims)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    c.bench_function("gplvm_transform_3645", |b| {
        b.iter(|| map.map(std::hint::black_box(&query)).unwrap())
    });
}

criterion_group!(benches, transform);
criterion_main!(benches);
