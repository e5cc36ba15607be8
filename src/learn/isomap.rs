//! Isomap (Tenenbaum, de Silva & Langford 2000): the k-nearest-neighbour
//! graph, geodesic distances by Dijkstra from every node, classical MDS of
//! the double-centred squared geodesics. Out-of-sample points use the
//! kernel-PCA (Nyström) formula as scikit-learn's `Isomap.transform` does:
//! geodesics through the new point's k neighbours, centred with the training
//! statistics, projected on `V Λ^{-1/2}`. A training point maps exactly to
//! its own embedding.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::error::{LearnError, check_dim};
use super::linalg::sym_eigen;
use super::neighbors::{knn_graph, nearest};
use super::points::Points;
use super::reducer::Reducer;

/// A fitted (or, before `fit`, empty) Isomap embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Isomap {
    pub dims: usize,
    pub k: usize,
    /// Training inputs (basis coordinates).
    pub train: Points,
    /// Geodesic distances between training points, N×N row-major.
    pub geodesic: Vec<f32>,
    /// `V Λ^{-1/2}`, N × dims: maps a centred kernel row to coordinates.
    pub projection: Points,
    /// Column means of the squared geodesic matrix and their mean.
    pub col_mean_sq: Vec<f64>,
    pub grand_mean_sq: f64,
}

impl Isomap {
    pub fn new(dims: usize, k: usize) -> Self {
        Self {
            dims,
            k,
            train: Points::zeros(0, 0),
            geodesic: Vec::new(),
            projection: Points::zeros(0, 0),
            col_mean_sq: Vec::new(),
            grand_mean_sq: 0.0,
        }
    }
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    // Min-heap on distance.
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
    }
}

fn dijkstra(adj: &[Vec<(usize, f64)>], src: usize, dist: &mut [f64]) {
    dist.fill(f64::INFINITY);
    dist[src] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Item(0.0, src));
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        for &(v, w) in &adj[u] {
            let nd = d + w;
            if nd < dist[v] {
                dist[v] = nd;
                heap.push(Item(nd, v));
            }
        }
    }
}

/// Number of connected components of an undirected adjacency list.
fn components(adj: &[Vec<(usize, f64)>]) -> usize {
    let mut seen = vec![false; adj.len()];
    let mut count = 0;
    for s in 0..adj.len() {
        if seen[s] {
            continue;
        }
        count += 1;
        let mut stack = vec![s];
        seen[s] = true;
        while let Some(u) = stack.pop() {
            for &(v, _) in &adj[u] {
                if !seen[v] {
                    seen[v] = true;
                    stack.push(v);
                }
            }
        }
    }
    count
}

impl Reducer for Isomap {
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError> {
        let n = y.len();
        if n < self.dims + 2 || n <= self.k {
            return Err(LearnError::TooFew {
                what: format!("Isomap to {} dims with k = {}", self.dims, self.k),
                need: (self.dims + 2).max(self.k + 1),
                got: n,
            });
        }
        let graph = knn_graph(y, self.k);
        let mut adj: Vec<Vec<(usize, f64)>> = graph.clone();
        for (i, nb) in graph.iter().enumerate() {
            for &(j, d) in nb {
                adj[j].push((i, d));
            }
        }
        let comps = components(&adj);
        if comps > 1 {
            return Err(LearnError::Disconnected {
                k: self.k,
                components: comps,
                suggest: 2 * self.k,
            });
        }
        let mut geo = vec![0.0f64; n * n];
        geo.par_chunks_mut(n)
            .enumerate()
            .for_each(|(s, row)| dijkstra(&adj, s, row));
        // Symmetrise: both directions are the same shortest path up to rounding.
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (geo[i * n + j] + geo[j * n + i]);
                geo[i * n + j] = m;
                geo[j * n + i] = m;
            }
        }
        let col_mean_sq: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| geo[i * n + j].powi(2)).sum::<f64>() / n as f64)
            .collect();
        let grand = col_mean_sq.iter().sum::<f64>() / n as f64;
        let b = faer::Mat::from_fn(n, n, |i, j| {
            -0.5 * (geo[i * n + j].powi(2) - col_mean_sq[i] - col_mean_sq[j] + grand)
        });
        let (values, vectors) = sym_eigen(b.as_ref(), "Isomap MDS")?;
        drop(b);
        let mut emb = Points::zeros(n, self.dims);
        let mut proj = Points::zeros(n, self.dims);
        for c in 0..self.dims {
            let col = n - 1 - c;
            let lambda = values[col];
            if lambda.is_nan() || lambda <= 0.0 {
                return Err(LearnError::Invalid(format!(
                    "Isomap: only {c} positive eigenvalues of the geodesic kernel; ask for at most {c} dims"
                )));
            }
            let s = lambda.sqrt();
            for i in 0..n {
                emb.row_mut(i)[c] = vectors[(i, col)] * s;
                proj.row_mut(i)[c] = vectors[(i, col)] / s;
            }
        }
        self.train = y.clone();
        self.geodesic = geo.iter().map(|&v| v as f32).collect();
        self.projection = proj;
        self.col_mean_sq = col_mean_sq;
        self.grand_mean_sq = grand;
        Ok(emb)
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        check_dim("Isomap input", self.train.dim(), y.len())?;
        let n = self.train.len();
        let nb = nearest(&self.train, y, self.k, None);
        let mut g = vec![f64::INFINITY; n];
        for &(i, d) in &nb {
            let row = &self.geodesic[i * n..(i + 1) * n];
            for (gj, &r) in g.iter_mut().zip(row) {
                let v = d + r as f64;
                if v < *gj {
                    *gj = v;
                }
            }
        }
        g.iter_mut().for_each(|v| *v *= *v);
        let row_mean = g.iter().sum::<f64>() / n as f64;
        let mut out = vec![0.0; self.dims];
        for (j, (gj, p)) in g.iter().zip(self.projection.rows()).enumerate() {
            let kj = -0.5 * (gj - row_mean - self.col_mean_sq[j] + self.grand_mean_sq);
            for (o, p) in out.iter_mut().zip(p) {
                *o += kj * p;
            }
        }
        Ok(out)
    }

    fn dim(&self) -> usize {
        self.dims
    }
}
