//! Very sparse random projection (P. Li, T. Hastie, K. Church, "Very Sparse
//! Random Projections", KDD 2006): y = R x / sqrt(k) with entries of R equal
//! to sqrt(s)·(+1, 0, -1) with probabilities (1/2s, 1 - 1/s, 1/2s), so
//! E‖y‖² = ‖x‖². The density 1/s defaults to 1/sqrt(D).
//!
//! The matrix is never dense: each line (a row or a column) keeps the
//! indices where its entry is +1 and where it is -1 (u16), generated from
//! the seed by geometric skips between non-zeros, which is exactly i.i.d.
//! Bernoulli(1/s) per entry without drawing D·k numbers. Two layouts:
//! [`Layout::ByInput`] (a line per input, scattered into the output) walks
//! only the non-zero inputs, so a silhouette that is mostly background
//! costs little; [`Layout::ByOutput`] (a line per output, gathered from the
//! input) sums in registers with no stores per entry, which is faster for
//! a dense input such as stage 2's.

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Indices are u16, so a buffer of 2^16 entries needs no bounds checks.
const MAX_INDEX: usize = 1 << 16;

/// How the non-zeros are stored, and so how a product is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// A line per input; for sparse inputs. Output dimension ≤ 65536.
    ByInput,
    /// A line per output; for dense inputs. Input dimension ≤ 65536.
    ByOutput,
}

/// The non-zeros, line by line: line l's entries are
/// `idx[start[l]..start[l + 1]]`, the first `plus[l]` of them +1 and the
/// rest -1, each part in increasing order.
struct Lines {
    start: Vec<u32>,
    plus: Vec<u32>,
    idx: Vec<u16>,
}

impl Lines {
    /// `count` lines of `len` entries, each non-zero with probability `density`.
    fn generate(count: usize, len: usize, density: f64, rng: &mut Xoshiro256PlusPlus) -> Self {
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
        let expected = (count as f64 * len as f64 * density * 1.01) as usize;
        let mut idx = Vec::with_capacity(expected);
        let mut start = Vec::with_capacity(count + 1);
        let mut plus = Vec::with_capacity(count);
        let mut minus = Vec::new();
        start.push(0);
        for _ in 0..count {
            minus.clear();
            let line_start = idx.len();
            let mut j = gap(rng) - 1;
            while j < len {
                if rng.random::<bool>() {
                    idx.push(j as u16);
                } else {
                    minus.push(j as u16);
                }
                j = j.saturating_add(gap(rng));
            }
            plus.push((idx.len() - line_start) as u32);
            idx.extend_from_slice(&minus);
            start.push(idx.len() as u32);
        }
        Self { start, plus, idx }
    }

    /// Line `l`'s +1 and -1 indices.
    /// Lines from their (positive, negative) index lists.
    fn from_lines(lines: impl Iterator<Item = (Vec<u16>, Vec<u16>)>) -> Self {
        let mut out = Self {
            start: vec![0],
            plus: Vec::new(),
            idx: Vec::new(),
        };
        for (pos, neg) in lines {
            out.plus.push(pos.len() as u32);
            out.idx.extend(pos);
            out.idx.extend(neg);
            out.start.push(out.idx.len() as u32);
        }
        out
    }

    #[inline(always)]
    fn line(&self, l: usize) -> (&[u16], &[u16]) {
        let (a, b) = (self.start[l] as usize, self.start[l + 1] as usize);
        self.idx[a..b].split_at(self.plus[l] as usize)
    }
}

pub struct SparseProjection {
    layout: Layout,
    input_dim: usize,
    output_dim: usize,
    /// sqrt(s / k): every non-zero entry is ±scale.
    scale: f32,
    lines: Lines,
    /// The output accumulator (`ByInput`) or a copy of the input (`ByOutput`).
    buf: Box<[f32; MAX_INDEX]>,
}

impl SparseProjection {
    /// A `input_dim` → `output_dim` projection with entries non-zero with
    /// probability `density` in (0, 1], drawn from `rng` line by line.
    pub fn generate(
        input_dim: usize,
        output_dim: usize,
        density: f64,
        layout: Layout,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Self {
        let (count, len) = match layout {
            Layout::ByInput => (input_dim, output_dim),
            Layout::ByOutput => (output_dim, input_dim),
        };
        assert!(len <= MAX_INDEX && density > 0.0 && density <= 1.0);
        Self {
            layout,
            input_dim,
            output_dim,
            scale: (1.0 / (density * output_dim as f64)).sqrt() as f32,
            lines: Lines::generate(count, len, density, rng),
            buf: vec![0.0; MAX_INDEX]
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
        self.lines.idx.len()
    }

    /// `y = R x / sqrt(k)`. Panics unless `x.len() == input_dim` and
    /// `y.len() == output_dim`.
    /// The same matrix cut between inputs `at − 1` and `at`: the halves'
    /// projections of the two parts of `x`, added, equal the projection of
    /// `x` (up to float rounding), so two threads can share the work.
    pub fn split_inputs(&self, at: usize) -> [SparseProjection; 2] {
        assert!(at <= self.input_dim, "split point beyond the input");
        let dims = [at, self.input_dim - at];
        let lines: [Lines; 2] = match self.layout {
            // One line per input: each half takes its inputs' lines.
            Layout::ByInput => {
                let take = |range: std::ops::Range<usize>| {
                    Lines::from_lines(range.map(|i| {
                        let (p, n) = self.lines.line(i);
                        (p.to_vec(), n.to_vec())
                    }))
                };
                [take(0..at), take(at..self.input_dim)]
            }
            // One line per output: each half keeps its share of every line.
            Layout::ByOutput => [0, 1].map(|h| {
                let part = |v: &[u16]| -> Vec<u16> {
                    v.iter()
                        .filter(|&&i| (i as usize >= at) == (h == 1))
                        .map(|&i| if h == 1 { i - at as u16 } else { i })
                        .collect()
                };
                Lines::from_lines((0..self.output_dim).map(|l| {
                    let (p, n) = self.lines.line(l);
                    (part(p), part(n))
                }))
            }),
        };
        let [a, b] = lines;
        [(dims[0], a), (dims[1], b)].map(|(input_dim, lines)| SparseProjection {
            layout: self.layout,
            input_dim,
            output_dim: self.output_dim,
            scale: self.scale,
            lines,
            buf: vec![0.0; MAX_INDEX]
                .into_boxed_slice()
                .try_into()
                .expect("exact length"),
        })
    }

    pub fn project(&mut self, x: &[f32], y: &mut [f32]) {
        assert_eq!(x.len(), self.input_dim, "projection input length");
        assert_eq!(y.len(), self.output_dim, "projection output length");
        match self.layout {
            Layout::ByInput => self.scatter(x, y),
            Layout::ByOutput => self.gather(x, y),
        }
    }

    /// Adds ±x_i into the outputs of each non-zero input; zeros cost nothing.
    fn scatter(&mut self, x: &[f32], y: &mut [f32]) {
        let acc = &mut *self.buf;
        for (i, &v) in x.iter().enumerate() {
            if v == 0.0 {
                continue;
            }
            let (pos, neg) = self.lines.line(i);
            for &c in pos {
                acc[c as usize] += v;
            }
            for &c in neg {
                acc[c as usize] -= v;
            }
        }
        for (o, a) in y.iter_mut().zip(&mut acc[..self.output_dim]) {
            *o = *a * self.scale;
            *a = 0.0;
        }
    }

    /// Sums ±x over each output's line, in eight independent partial sums
    /// so the additions overlap instead of waiting on each other.
    fn gather(&mut self, x: &[f32], y: &mut [f32]) {
        let xs = &mut *self.buf;
        xs[..x.len()].copy_from_slice(x);
        let xs = &*xs;
        for (j, o) in y.iter_mut().enumerate() {
            let (pos, neg) = self.lines.line(j);
            let mut lanes = [0.0f32; 8];
            let mut add = |indices: &[u16], sign: f32| {
                let mut chunks = indices.chunks_exact(8);
                for c in &mut chunks {
                    for l in 0..8 {
                        lanes[l] += sign * xs[c[l] as usize];
                    }
                }
                for (l, &i) in chunks.remainder().iter().enumerate() {
                    lanes[l] += sign * xs[i as usize];
                }
            };
            add(pos, 1.0);
            add(neg, -1.0);
            let [a, b, c, d, e, f, g, h] = lanes;
            *o = (((a + b) + (c + d)) + ((e + f) + (g + h))) * self.scale;
        }
    }

    /// The dense matrix entry (row = output, column = input), for tests.
    #[cfg(test)]
    fn entry(&self, out: usize, input: usize) -> f32 {
        let (line, at) = match self.layout {
            Layout::ByInput => (input, out),
            Layout::ByOutput => (out, input),
        };
        let (pos, neg) = self.lines.line(line);
        if pos.contains(&(at as u16)) {
            self.scale
        } else if neg.contains(&(at as u16)) {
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
    fn sparse_products_equal_the_dense_one_in_both_layouts() {
        let mut r = rng(2);
        let x: Vec<f32> = (0..300)
            .map(|i| if i % 3 == 0 { 0.0 } else { r.random::<f32>() })
            .collect();
        for layout in [Layout::ByInput, Layout::ByOutput] {
            let mut p = SparseProjection::generate(300, 70, 0.1, layout, &mut rng(1));
            let mut y = vec![0.0; 70];
            p.project(&x, &mut y);
            for (j, &yj) in y.iter().enumerate() {
                let dense: f64 = (0..300).map(|i| p.entry(j, i) as f64 * x[i] as f64).sum();
                assert!(
                    (yj as f64 - dense).abs() < 1e-4,
                    "{layout:?} y[{j}] {yj} vs {dense}"
                );
            }
            // A second call starts from clean buffers.
            let mut again = vec![0.0; 70];
            p.project(&x, &mut again);
            assert_eq!(y, again);
        }
    }

    #[test]
    fn the_halves_of_a_split_add_up_to_the_whole_in_both_layouts() {
        let mut r = rng(4);
        let x: Vec<f32> = (0..300).map(|_| r.random::<f32>()).collect();
        for layout in [Layout::ByInput, Layout::ByOutput] {
            let mut p = SparseProjection::generate(300, 70, 0.1, layout, &mut rng(5));
            let mut whole = vec![0.0; 70];
            p.project(&x, &mut whole);
            let [mut a, mut b] = p.split_inputs(120);
            assert_eq!((a.input_dim(), b.input_dim()), (120, 180));
            assert_eq!(a.nnz() + b.nnz(), p.nnz());
            let (mut ya, mut yb) = (vec![0.0; 70], vec![0.0; 70]);
            a.project(&x[..120], &mut ya);
            b.project(&x[120..], &mut yb);
            for j in 0..70 {
                assert!((ya[j] + yb[j] - whole[j]).abs() < 1e-4, "{layout:?} y[{j}]");
            }
        }
    }

    #[test]
    fn density_signs_and_scale_follow_li() {
        let (d, k) = (36_300, 7175);
        let density = 1.0 / (d as f64).sqrt();
        for layout in [Layout::ByInput, Layout::ByOutput] {
            let p = SparseProjection::generate(d, k, density, layout, &mut rng(3));
            let expected = d as f64 * k as f64 * density;
            let nnz = p.nnz() as f64;
            // Binomial: sd = sqrt(expected) ≈ 1170; allow 5 sd.
            assert!(
                (nnz - expected).abs() < 5.0 * expected.sqrt(),
                "nnz {nnz} vs {expected}"
            );
            let plus: f64 = p.lines.plus.iter().map(|&c| c as f64).sum();
            assert!(
                (plus / nnz - 0.5).abs() < 0.005,
                "share of +1: {}",
                plus / nnz
            );
            assert_eq!(p.scale, (1.0 / (density * k as f64)).sqrt() as f32);
            let len = if layout == Layout::ByInput { k } else { d };
            for l in 0..p.lines.plus.len() {
                let (pos, neg) = p.lines.line(l);
                assert!(pos.windows(2).all(|w| w[0] < w[1]) && neg.windows(2).all(|w| w[0] < w[1]));
                assert!(pos.iter().chain(neg).all(|&c| (c as usize) < len));
            }
        }
    }

    #[test]
    fn same_seed_same_matrix_and_density_one_is_dense() {
        let make =
            |seed| SparseProjection::generate(500, 100, 0.05, Layout::ByInput, &mut rng(seed));
        let (a, b, c) = (make(7), make(7), make(8));
        assert_eq!(
            (&a.lines.start, &a.lines.plus, &a.lines.idx),
            (&b.lines.start, &b.lines.plus, &b.lines.idx)
        );
        assert_ne!(a.lines.idx, c.lines.idx);
        let full = SparseProjection::generate(20, 30, 1.0, Layout::ByOutput, &mut rng(1));
        assert_eq!(full.nnz(), 600);
    }
}
