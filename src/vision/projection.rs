//! Very sparse random projection (P. Li, T. Hastie, K. Church, "Very Sparse
//! Random Projections", KDD 2006): y = R x / sqrt(k) with entries of R equal
//! to sqrt(s)·(+1, 0, -1) with probabilities (1/2s, 1 - 1/s, 1/2s), so
//! E‖y‖² = ‖x‖². The density 1/s defaults to 1/sqrt(D).
//!
//! The matrix is never dense: each input index keeps the output columns
//! where its entry is +1 and where it is -1 (u16 indices), generated from
//! the seed by geometric skips between non-zeros, which is exactly i.i.d.
//! Bernoulli(1/s) per entry without drawing D·k numbers. Projecting walks
//! only the non-zero inputs, so a silhouette that is mostly background
//! costs little.

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Indices are u16, so an accumulator of 2^16 entries needs no bounds checks.
const MAX_OUTPUT: usize = 1 << 16;

pub struct SparseProjection {
    input_dim: usize,
    output_dim: usize,
    /// sqrt(s / k): every non-zero entry is ±scale.
    scale: f32,
    /// Input i's entries are `cols[start[i]..start[i + 1]]`: the first
    /// `plus[i]` are +1, the rest -1, each part in increasing order.
    start: Vec<u32>,
    plus: Vec<u32>,
    cols: Vec<u16>,
    acc: Box<[f32; MAX_OUTPUT]>,
}

impl SparseProjection {
    /// A `input_dim` → `output_dim` projection (output_dim ≤ 65536) with
    /// entries non-zero with probability `density` in (0, 1], drawn from `rng`.
    pub fn generate(
        input_dim: usize,
        output_dim: usize,
        density: f64,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Self {
        assert!(output_dim <= MAX_OUTPUT && density > 0.0 && density <= 1.0);
        let log_q = (1.0 - density).ln();
        // 1 + floor(ln u / ln q) for u in (0, 1] is geometric: P(gap > g) = q^g.
        let gap = |rng: &mut Xoshiro256PlusPlus| -> usize {
            let u = 1.0 - rng.random::<f64>();
            if density >= 1.0 {
                1
            } else {
                1 + (u.ln() / log_q).floor() as usize
            }
        };
        let expected = (input_dim as f64 * output_dim as f64 * density * 1.01) as usize;
        let mut cols = Vec::with_capacity(expected);
        let mut start = Vec::with_capacity(input_dim + 1);
        let mut plus = Vec::with_capacity(input_dim);
        let mut minus = Vec::new();
        start.push(0);
        for _ in 0..input_dim {
            minus.clear();
            let row_start = cols.len();
            let mut j = gap(rng) - 1;
            while j < output_dim {
                if rng.random::<bool>() {
                    cols.push(j as u16);
                } else {
                    minus.push(j as u16);
                }
                j = j.saturating_add(gap(rng));
            }
            plus.push((cols.len() - row_start) as u32);
            cols.extend_from_slice(&minus);
            start.push(cols.len() as u32);
        }
        Self {
            input_dim,
            output_dim,
            scale: (1.0 / (density * output_dim as f64)).sqrt() as f32,
            start,
            plus,
            cols,
            acc: vec![0.0; MAX_OUTPUT]
                .into_boxed_slice()
                .try_into()
                .expect("exact length"),
        }
    }

    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    pub fn output_dim(&self) -> usize {
        self.output_dim
    }

    /// Non-zero entries stored.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// `y = R x / sqrt(k)`; zero entries of `x` cost nothing. Panics unless
    /// `x.len() == input_dim` and `y.len() == output_dim`.
    pub fn project(&mut self, x: &[f32], y: &mut [f32]) {
        assert_eq!(x.len(), self.input_dim, "projection input length");
        assert_eq!(y.len(), self.output_dim, "projection output length");
        let acc = &mut *self.acc;
        for (i, &v) in x.iter().enumerate() {
            if v == 0.0 {
                continue;
            }
            let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
            let (pos, neg) = self.cols[a..b].split_at(self.plus[i] as usize);
            for &c in pos {
                acc[c as usize] += v;
            }
            for &c in neg {
                acc[c as usize] -= v;
            }
        }
        let scale = self.scale;
        for (o, a) in y.iter_mut().zip(&mut acc[..self.output_dim]) {
            *o = *a * scale;
            *a = 0.0;
        }
    }

    /// The dense matrix entry (row = output, column = input), for tests.
    #[cfg(test)]
    fn entry(&self, out: usize, input: usize) -> f32 {
        let (a, b) = (self.start[input] as usize, self.start[input + 1] as usize);
        let (pos, neg) = self.cols[a..b].split_at(self.plus[input] as usize);
        if pos.contains(&(out as u16)) {
            self.scale
        } else if neg.contains(&(out as u16)) {
            -self.scale
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn rng(seed: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(seed)
    }

    #[test]
    fn sparse_product_equals_the_dense_one() {
        let mut p = SparseProjection::generate(300, 70, 0.1, &mut rng(1));
        let mut r = rng(2);
        let x: Vec<f32> = (0..300)
            .map(|i| if i % 3 == 0 { 0.0 } else { r.random::<f32>() })
            .collect();
        let mut y = vec![0.0; 70];
        p.project(&x, &mut y);
        for (j, &yj) in y.iter().enumerate() {
            let dense: f64 = (0..300).map(|i| p.entry(j, i) as f64 * x[i] as f64).sum();
            assert!((yj as f64 - dense).abs() < 1e-4, "y[{j}] {yj} vs {dense}");
        }
        // A second call starts from a clean accumulator.
        let mut again = vec![0.0; 70];
        p.project(&x, &mut again);
        assert_eq!(y, again);
    }

    #[test]
    fn density_signs_and_scale_follow_li() {
        let (d, k) = (36_300, 7175);
        let density = 1.0 / (d as f64).sqrt();
        let p = SparseProjection::generate(d, k, density, &mut rng(3));
        let expected = d as f64 * k as f64 * density;
        let nnz = p.nnz() as f64;
        // Binomial: sd = sqrt(expected) ≈ 1170; allow 5 sd.
        assert!(
            (nnz - expected).abs() < 5.0 * expected.sqrt(),
            "nnz {nnz} vs {expected}"
        );
        let plus: f64 = p.plus.iter().map(|&c| c as f64).sum();
        assert!(
            (plus / nnz - 0.5).abs() < 0.005,
            "share of +1: {}",
            plus / nnz
        );
        let want = (1.0 / (density * k as f64)).sqrt() as f32;
        assert_eq!(p.scale, want);
        for i in 0..d {
            let (a, b) = (p.start[i] as usize, p.start[i + 1] as usize);
            let (pos, neg) = p.cols[a..b].split_at(p.plus[i] as usize);
            assert!(pos.windows(2).all(|w| w[0] < w[1]) && neg.windows(2).all(|w| w[0] < w[1]));
            assert!(pos.iter().chain(neg).all(|&c| (c as usize) < k));
        }
    }

    #[test]
    fn same_seed_same_matrix_and_density_one_is_dense() {
        let a = SparseProjection::generate(500, 100, 0.05, &mut rng(7));
        let b = SparseProjection::generate(500, 100, 0.05, &mut rng(7));
        assert_eq!((&a.start, &a.plus, &a.cols), (&b.start, &b.plus, &b.cols));
        let c = SparseProjection::generate(500, 100, 0.05, &mut rng(8));
        assert_ne!(a.cols, c.cols);
        let full = SparseProjection::generate(20, 30, 1.0, &mut rng(1));
        assert_eq!(full.nnz(), 600);
    }
}
