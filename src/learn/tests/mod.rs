//! Correctness tests of the learning numerics on small problems.

mod gp;
mod gplvm;
mod model;
mod plots;
mod reducers;
mod sgplvm;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::points::Points;

/// Uniform random points in [-1, 1]^dim.
pub fn random_points(n: usize, dim: usize, seed: u64) -> Points {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    Points::new(
        n,
        dim,
        (0..n * dim).map(|_| rng.random_range(-1.0..1.0)).collect(),
    )
}

/// Central finite-difference gradient of `f` at `x`.
pub fn fd_gradient(f: impl Fn(&[f64]) -> f64, x: &[f64], h: f64) -> Vec<f64> {
    (0..x.len())
        .map(|p| {
            let mut a = x.to_vec();
            let mut b = x.to_vec();
            a[p] += h;
            b[p] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
        .collect()
}

/// Asserts that the analytic gradient of `f` at `p` matches central
/// differences to a relative error below 1e-5 (components smaller than 1e-3
/// of the largest are compared against that floor).
pub fn assert_gradient(f: impl Fn(&[f64]) -> (f64, Vec<f64>), p: &[f64]) {
    let (_, g) = f(p);
    let fd = fd_gradient(|p| f(p).0, p, 1e-5);
    let scale = fd.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let err = max_rel_err(&g, &fd, 1e-3 * scale);
    assert!(err < 1e-5, "relative gradient error {err:e}");
}

/// Largest |a − b| / max(|b|, floor).
pub fn max_rel_err(a: &[f64], b: &[f64], floor: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(floor))
        .fold(0.0, f64::max)
}

/// |Pearson correlation| of two equally long series.
pub fn abs_corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma) * (x - ma)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb) * (y - mb)).sum();
    (cov / (va * vb).sqrt()).abs()
}
