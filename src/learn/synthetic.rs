//! Seeded synthetic manifolds for tests and benchmarks: the swiss roll and
//! the S-curve (as scikit-learn's generators define them), each returned with
//! its intrinsic coordinates.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::points::Points;

/// `n` points of the swiss roll in 3-D and their intrinsic (t, height).
pub fn swiss_roll(n: usize, noise: f64, seed: u64) -> (Points, Points) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let gauss = Normal::new(0.0, 1.0).expect("unit normal");
    let mut x = Vec::with_capacity(3 * n);
    let mut t = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let u: f64 = 1.5 * std::f64::consts::PI * (1.0 + 2.0 * rng.random::<f64>());
        let h: f64 = 21.0 * rng.random::<f64>();
        x.extend([u * u.cos(), h, u * u.sin()].map(|v| v + noise * gauss.sample(&mut rng)));
        t.extend([u, h]);
    }
    (Points::new(n, 3, x), Points::new(n, 2, t))
}

/// `n` points of the S-curve in 3-D and their intrinsic (t, height).
pub fn s_curve(n: usize, seed: u64) -> (Points, Points) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut x = Vec::with_capacity(3 * n);
    let mut t = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let u: f64 = 3.0 * std::f64::consts::PI * (rng.random::<f64>() - 0.5);
        let h: f64 = 2.0 * rng.random::<f64>();
        x.extend([u.sin(), h, u.signum() * (u.cos() - 1.0)]);
        t.extend([u, h]);
    }
    (Points::new(n, 3, x), Points::new(n, 2, t))
}
