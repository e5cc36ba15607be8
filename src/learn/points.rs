//! A dense set of samples stored row-major (one sample per contiguous row):
//! per-sample loops (kernels, neighbours) read rows directly, and faer sees
//! the same memory as an N×D matrix without a copy.

use faer::linalg::matmul::matmul;
use faer::{Accum, ColMut, ColRef, Mat, MatRef, Par};

/// N samples of dimension D, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Points {
    n: usize,
    dim: usize,
    data: Vec<f64>,
}

impl Points {
    /// Wraps row-major `data` of `n` samples; `data.len()` must be `n * dim`.
    pub fn new(n: usize, dim: usize, data: Vec<f64>) -> Self {
        assert_eq!(
            data.len(),
            n * dim,
            "Points::new: {n}x{dim} needs {} values",
            n * dim
        );
        Self { n, dim, data }
    }

    pub fn zeros(n: usize, dim: usize) -> Self {
        Self::new(n, dim, vec![0.0; n * dim])
    }

    /// Copies a faer matrix (samples as rows).
    pub fn from_mat(m: MatRef<'_, f64>) -> Self {
        let (n, dim) = m.shape();
        let mut data = Vec::with_capacity(n * dim);
        for i in 0..n {
            data.extend((0..dim).map(|j| m[(i, j)]));
        }
        Self { n, dim, data }
    }

    /// Builds from rows of equal length.
    pub fn from_rows(rows: &[Vec<f64>]) -> Self {
        let dim = rows.first().map_or(0, Vec::len);
        let data: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
        Self::new(rows.len(), dim, data)
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.dim..(i + 1) * self.dim]
    }

    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> {
        (0..self.n).map(move |i| self.row(i))
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The same memory as an N×D faer matrix.
    pub fn as_mat(&self) -> MatRef<'_, f64> {
        MatRef::from_row_major_slice(&self.data, self.n, self.dim)
    }

    /// An owned column-major copy, for factorisations.
    pub fn to_mat(&self) -> Mat<f64> {
        self.as_mat().to_owned()
    }

    /// The samples at `idx`, in that order.
    pub fn select(&self, idx: &[usize]) -> Self {
        let mut data = Vec::with_capacity(idx.len() * self.dim);
        for &i in idx {
            data.extend_from_slice(self.row(i));
        }
        Self::new(idx.len(), self.dim, data)
    }

    /// The first `d` coordinates of every sample.
    pub fn leading(&self, d: usize) -> Self {
        let d = d.min(self.dim);
        let mut data = Vec::with_capacity(self.n * d);
        for r in self.rows() {
            data.extend_from_slice(&r[..d]);
        }
        Self::new(self.n, d, data)
    }

    /// The squared norm of every row, for [`sq_dists_to`](Self::sq_dists_to).
    pub fn sq_norms(&self) -> Vec<f64> {
        self.rows().map(sq_norm).collect()
    }

    /// Squared distances from every row to `q` into `out`, as
    /// `|a|² + |q|² − 2 a·q` with one matrix-vector product (faer picks
    /// AVX2/AVX-512 at run time: several times a per-row loop on one thread).
    /// `norms` are [`sq_norms`](Self::sq_norms). The form cancels: absolute
    /// error ~1e-16 |a|², harmless inside a kernel; a neighbour search that
    /// needs exact small distances recomputes its chosen few with [`sq_dist`].
    pub fn sq_dists_to(&self, norms: &[f64], q: &[f64], out: &mut Vec<f64>) {
        assert_eq!(q.len(), self.dim, "Points::sq_dists_to: query dimension");
        assert_eq!(norms.len(), self.n, "Points::sq_dists_to: one norm per row");
        out.clear();
        out.resize(self.n, 0.0);
        matmul(
            ColMut::from_slice_mut(out).as_mat_mut(),
            Accum::Replace,
            self.as_mat(),
            ColRef::from_slice(q).as_mat(),
            -2.0,
            Par::Seq,
        );
        clear_upper_simd_state();
        let qq = sq_norm(q);
        for (d, n) in out.iter_mut().zip(norms) {
            *d = (*d + n + qq).max(0.0);
        }
    }

    /// Columns `cols` of every sample, in that order.
    pub fn columns(&self, cols: &[usize]) -> Self {
        let data = self
            .rows()
            .flat_map(|r| cols.iter().map(|&c| r[c]))
            .collect();
        Self::new(self.n, cols.len(), data)
    }

    /// Column `j` as a vector.
    pub fn column(&self, j: usize) -> Vec<f64> {
        self.rows().map(|r| r[j]).collect()
    }
}

/// Squared Euclidean norm.
pub fn sq_norm(a: &[f64]) -> f64 {
    a.iter().map(|v| v * v).sum()
}

/// Squared Euclidean distance. Eight independent partial sums: a single
/// running sum is one long dependency chain the compiler may not reorder, so
/// it runs scalar; split, it vectorises (4-6x faster at 30-80 dimensions, the
/// inner loop of every kernel and neighbour search).
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            let d = x[k] - y[k];
            acc[k] += d * d;
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| (x - y) * (x - y)).sum();
    acc.iter().sum::<f64>() + tail
}

/// Clears the upper halves of the vector registers. faer's kernels run
/// AVX-512 on the calling thread under `Par::Seq` and can leave them dirty;
/// the scalar SSE code after them (libm's `exp` above all) then pays a
/// state-transition penalty per instruction: measured 4x slower GP
/// predictions until cleared.
#[inline]
pub fn clear_upper_simd_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX is present (checked above).
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}
