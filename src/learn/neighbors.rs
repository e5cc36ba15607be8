//! Nearest neighbours by brute force in the PCA basis: the all-pairs graph
//! for fitting (squared distances from blocked GEMMs, `|a|² + |b|² − 2 a·b`)
//! and a single-query scan for out-of-sample points.

use faer::Mat;

use super::points::{Points, sq_dist};

/// A neighbour: sample index and Euclidean distance.
pub type Neighbor = (usize, f64);

/// The `k` nearest samples of `points` to `q` (ascending distance), skipping `exclude`.
pub fn nearest(points: &Points, q: &[f64], k: usize, exclude: Option<usize>) -> Vec<Neighbor> {
    let mut best: Vec<(usize, f64)> = Vec::with_capacity(k + 1);
    for (i, r) in points.rows().enumerate() {
        if Some(i) == exclude {
            continue;
        }
        let d = sq_dist(r, q);
        if best.len() < k || d < best[best.len() - 1].1 {
            let pos = best.partition_point(|&(_, b)| b <= d);
            best.insert(pos, (i, d));
            best.truncate(k);
        }
    }
    best.into_iter().map(|(i, d)| (i, d.sqrt())).collect()
}

/// For every sample, its `k` nearest other samples (ascending distance).
pub fn knn_graph(points: &Points, k: usize) -> Vec<Vec<Neighbor>> {
    let n = points.len();
    let k = k.min(n.saturating_sub(1));
    let norms = points.sq_norms();
    let all = points.as_mat();
    let mut out = Vec::with_capacity(n);
    const BLOCK: usize = 512;
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let block = all.subrows(start, end - start);
        let gram: Mat<f64> = block * all.transpose();
        for bi in 0..end - start {
            let i = start + bi;
            let mut row: Vec<(usize, f64)> = (0..n)
                .filter(|&j| j != i)
                .map(|j| (j, (norms[i] + norms[j] - 2.0 * gram[(bi, j)]).max(0.0)))
                .collect();
            if k < row.len() {
                row.select_nth_unstable_by(k, |a, b| a.1.total_cmp(&b.1));
                row.truncate(k);
            }
            // Exact distances for the chosen few: the GEMM form cancels badly for near-duplicates.
            let mut row: Vec<Neighbor> = row
                .into_iter()
                .map(|(j, _)| (j, sq_dist(points.row(i), points.row(j)).sqrt()))
                .collect();
            row.sort_by(|a, b| a.1.total_cmp(&b.1));
            out.push(row);
        }
        start = end;
    }
    out
}
