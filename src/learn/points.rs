//! A dense set of samples stored row-major (one sample per contiguous row):
//! per-sample loops (kernels, neighbours) read rows directly, and faer sees
//! the same memory as an N×D matrix without a copy.

use faer::{Mat, MatRef};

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

/// Squared Euclidean distance.
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}
