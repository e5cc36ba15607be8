//! GP regression at the report's size: fitting (hyperparameters on the
//! configured subset, then the exact solve on all 3645 points, inducing
//! points for σ) on 3645 × 30 inputs, and one prediction (mean and σ of 3
//! joints). The inputs are a smooth 3-D manifold embedded in 30 dimensions,
//! like reduced silhouette features of 3 joint angles.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::Config;
use visroad::learn::setup::gp_settings;
use visroad::learn::{Gp, Points};

fn data(n: usize, seed: u64) -> (Points, Points) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let proj: Vec<([f64; 3], f64)> = (0..30)
        .map(|_| {
            (
                [
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                ],
                rng.random_range(0.0..6.3),
            )
        })
        .collect();
    let mut x = Vec::with_capacity(n * 30);
    let mut y = Vec::with_capacity(n * 3);
    for _ in 0..n {
        let t: [f64; 3] = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        x.extend(
            proj.iter()
                .map(|(a, b)| (a[0] * t[0] + a[1] * t[1] + a[2] * t[2] + b).sin()),
        );
        y.extend(t.map(|v| 60.0 * v));
    }
    (Points::new(n, 30, x), Points::new(n, 3, y))
}

fn gp(c: &mut Criterion) {
    let cfg = Config::embedded().unwrap();
    let settings = gp_settings(&cfg);
    let (x, y) = data(3645, 1);
    let mut group = c.benchmark_group("gp");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(60));
    group.bench_function("fit_3645x30_with_hyperparameters", |b| {
        b.iter(|| Gp::fit(&x, &y, &settings).unwrap())
    });
    group.finish();
    let (gp, _) = Gp::fit(&x, &y, &settings).unwrap();
    let (q, _) = data(256, 2);
    let mut k = 0;
    c.bench_function("gp_predict_3645x30_3_joints", |b| {
        b.iter(|| {
            k = (k + 1) % q.len();
            std::hint::black_box(gp.predict(q.row(k)).unwrap())
        })
    });
}

criterion_group!(benches, gp);
criterion_main!(benches);
