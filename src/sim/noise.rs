//! Fast, seeded per-pixel Gaussian sensor noise and the slow global
//! brightness drift of the simulated cameras.
//!
//! Noise comes from a table of 65536 standard-normal quantiles indexed by
//! 16-bit chunks of a xoshiro256++ stream seeded per (seed, frame, camera):
//! four samples per 64-bit draw, so the renderer meets its frame-rate budget
//! while every frame stays reproducible on its own.

use rand::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Standard-normal quantiles at the centres of 65536 equal-probability bins.
pub struct NoiseTable {
    quantiles: Vec<f32>,
}

impl NoiseTable {
    pub fn new() -> Self {
        const N: usize = 1 << 16;
        let quantiles = (0..N)
            .map(|i| inverse_normal_cdf((i as f64 + 0.5) / N as f64) as f32)
            .collect();
        Self { quantiles }
    }

    /// A deterministic stream of N(0, sigma²) samples for one frame of one camera.
    pub fn stream(&self, seed: u64, frame: u64, camera: u64, sigma: f32) -> NoiseStream<'_> {
        let key = seed
            ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ camera.wrapping_mul(0xD1B5_4A32_D192_ED03);
        NoiseStream {
            table: &self.quantiles,
            rng: Xoshiro256PlusPlus::seed_from_u64(key),
            bits: 0,
            left: 0,
            sigma,
        }
    }
}

impl Default for NoiseTable {
    fn default() -> Self {
        Self::new()
    }
}

/// Samples drawn one by one from a [`NoiseTable`].
pub struct NoiseStream<'a> {
    table: &'a [f32],
    rng: Xoshiro256PlusPlus,
    bits: u64,
    left: u32,
    sigma: f32,
}

impl NoiseStream<'_> {
    #[inline]
    pub fn sample(&mut self) -> f32 {
        if self.left == 0 {
            self.bits = self.rng.next_u64();
            self.left = 4;
        }
        let idx = (self.bits & 0xFFFF) as usize;
        self.bits >>= 16;
        self.left -= 1;
        // The table has exactly 65536 entries and idx < 65536.
        self.table[idx] * self.sigma
    }

    /// The next `out.len()` samples, as many calls of [`sample`](Self::sample)
    /// would give them, without a branch per sample.
    pub fn fill(&mut self, out: &mut [f32]) {
        let mut rest = out;
        while self.left > 0 && !rest.is_empty() {
            rest[0] = self.sample();
            rest = &mut rest[1..];
        }
        let mut chunks = rest.chunks_exact_mut(4);
        for c in &mut chunks {
            let bits = self.rng.next_u64();
            for (k, o) in c.iter_mut().enumerate() {
                *o = self.table[((bits >> (16 * k)) & 0xFFFF) as usize] * self.sigma;
            }
        }
        for o in chunks.into_remainder() {
            *o = self.sample();
        }
    }
}

/// Multiplicative brightness of camera `camera` at time `t_s`: a slow
/// sinusoid, phase-shifted per camera as auto-exposure would drift.
pub fn drift_gain(amplitude: f64, period_s: f64, t_s: f64, camera: usize) -> f64 {
    let phase = camera as f64 * 1.9;
    1.0 + amplitude * (std::f64::consts::TAU * t_s / period_s + phase).sin()
}

/// Acklam's rational approximation of the standard normal quantile
/// (relative error below 1.2e-9), which is plenty for sensor noise.
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let plow = 0.02425;
    if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bulk_samples_are_the_one_by_one_samples() {
        let t = NoiseTable::new();
        let mut one = t.stream(3, 4, 1, 2.0);
        let expected: Vec<f32> = (0..1003).map(|_| one.sample()).collect();
        let mut bulk = t.stream(3, 4, 1, 2.0);
        let mut got = vec![0.0; 1003];
        // Uneven pieces: a draw's four samples straddle the calls.
        let (a, rest) = got.split_at_mut(1);
        bulk.fill(a);
        let (b, c) = rest.split_at_mut(502);
        bulk.fill(b);
        c[0] = bulk.sample();
        bulk.fill(&mut c[1..]);
        assert_eq!(got, expected);
    }

    #[test]
    fn quantiles_are_standard_normal() {
        assert!(inverse_normal_cdf(0.5).abs() < 1e-9);
        assert!((inverse_normal_cdf(0.975) - 1.959964).abs() < 1e-5);
        assert!((inverse_normal_cdf(0.025) + 1.959964).abs() < 1e-5);
        let t = NoiseTable::new();
        let mut s = t.stream(1, 2, 0, 3.0);
        let xs: Vec<f64> = (0..200_000).map(|_| s.sample() as f64).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var.sqrt() - 3.0).abs() < 0.03, "sigma {}", var.sqrt());
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let t = NoiseTable::new();
        let a: Vec<f32> = {
            let mut s = t.stream(7, 10, 1, 1.0);
            (0..16).map(|_| s.sample()).collect()
        };
        let b: Vec<f32> = {
            let mut s = t.stream(7, 10, 1, 1.0);
            (0..16).map(|_| s.sample()).collect()
        };
        let c: Vec<f32> = {
            let mut s = t.stream(7, 11, 1, 1.0);
            (0..16).map(|_| s.sample()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
