//! A static kd-tree over points of any dimension (joint space, weighted):
//! nearest and k-nearest neighbours with a filter, so callers can skip
//! invalid, blocked or redundant points without a second structure.

pub use crate::learn::sq_dist as dist2;

/// Euclidean distance.
pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    dist2(a, b).sqrt()
}

/// Points in a leaf before it is split.
const LEAF: usize = 8;

#[derive(Debug, Clone, Copy)]
struct Node {
    /// Range of `ids`/`pts` rows below this node.
    start: u32,
    end: u32,
    /// Split coordinate, or `u32::MAX` for a leaf.
    axis: u32,
    split: f64,
    left: u32,
    right: u32,
}

/// A kd-tree; squared Euclidean distances throughout.
#[derive(Debug, Clone)]
pub struct KdTree {
    dim: usize,
    /// Point coordinates in tree order, `dim` per point.
    pts: Vec<f64>,
    /// The caller's id of each point, in tree order.
    ids: Vec<u32>,
    nodes: Vec<Node>,
}

impl KdTree {
    /// A tree over `points` (`dim` coordinates each), point `i` having id `i`.
    pub fn new(points: &[f64], dim: usize) -> Self {
        let n = points.len() / dim.max(1);
        Self::with_ids(points, dim, (0..n as u32).collect())
    }

    /// A tree over `points` whose ids are `ids` (one per point).
    pub fn with_ids(points: &[f64], dim: usize, mut ids: Vec<u32>) -> Self {
        let dim = dim.max(1);
        assert_eq!(points.len(), ids.len() * dim, "one id per point");
        let mut order: Vec<u32> = (0..ids.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * ids.len() / LEAF + 1);
        build(points, dim, &mut order, 0, &mut nodes);
        let pts = order
            .iter()
            .flat_map(|&i| &points[i as usize * dim..(i as usize + 1) * dim])
            .copied()
            .collect();
        ids = order.iter().map(|&i| ids[i as usize]).collect();
        Self {
            dim,
            pts,
            ids,
            nodes,
        }
    }

    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The nearest point to `q` that `accept(id, dist²)` takes: `(id, dist²)`.
    pub fn nearest(&self, q: &[f64], accept: impl Fn(u32, f64) -> bool) -> Option<(u32, f64)> {
        let mut best = Vec::with_capacity(1);
        self.knn_into(q, 1, accept, &mut best);
        best.first().map(|&(d, id)| (id, d))
    }

    /// The `k` nearest accepted points to `q` as `(dist², id)`, nearest first.
    pub fn knn_into(
        &self,
        q: &[f64],
        k: usize,
        accept: impl Fn(u32, f64) -> bool,
        out: &mut Vec<(f64, u32)>,
    ) {
        out.clear();
        if k == 0 || self.nodes.is_empty() {
            return;
        }
        self.search(0, q, k, &accept, out);
    }

    fn search(
        &self,
        node: usize,
        q: &[f64],
        k: usize,
        accept: &impl Fn(u32, f64) -> bool,
        out: &mut Vec<(f64, u32)>,
    ) {
        let n = self.nodes[node];
        if n.axis == u32::MAX {
            for row in n.start as usize..n.end as usize {
                let p = &self.pts[row * self.dim..(row + 1) * self.dim];
                let d = dist2(p, q);
                let worst = if out.len() == k {
                    out[k - 1].0
                } else {
                    f64::INFINITY
                };
                if d < worst && accept(self.ids[row], d) {
                    let at = out.partition_point(|&(e, _)| e <= d);
                    if out.len() == k {
                        out.pop();
                    }
                    out.insert(at, (d, self.ids[row]));
                }
            }
            return;
        }
        let diff = q[n.axis as usize] - n.split;
        let (near, far) = if diff < 0.0 {
            (n.left, n.right)
        } else {
            (n.right, n.left)
        };
        self.search(near as usize, q, k, accept, out);
        if out.len() < k || diff * diff < out[k - 1].0 {
            self.search(far as usize, q, k, accept, out);
        }
    }
}

/// Builds the subtree over `order[..]` (rows `base..`), splitting at the
/// median of the widest coordinate; returns the node's index.
fn build(points: &[f64], dim: usize, order: &mut [u32], base: usize, nodes: &mut Vec<Node>) -> u32 {
    let me = nodes.len() as u32;
    nodes.push(Node {
        start: base as u32,
        end: (base + order.len()) as u32,
        axis: u32::MAX,
        split: 0.0,
        left: 0,
        right: 0,
    });
    if order.len() <= LEAF {
        return me;
    }
    let coord = |i: u32, a: usize| points[i as usize * dim + a];
    let spread = |a: usize| {
        let (lo, hi) = order.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &i| {
            (lo.min(coord(i, a)), hi.max(coord(i, a)))
        });
        hi - lo
    };
    let axis = (0..dim)
        .max_by(|&a, &b| spread(a).total_cmp(&spread(b)))
        .unwrap_or(0);
    if spread(axis) <= 0.0 {
        // All points coincide: nothing to split.
        return me;
    }
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| coord(a, axis).total_cmp(&coord(b, axis)));
    let split = coord(order[mid], axis);
    let (lo, hi) = order.split_at_mut(mid);
    let left = build(points, dim, lo, base, nodes);
    let right = build(points, dim, hi, base + mid, nodes);
    let n = &mut nodes[me as usize];
    n.axis = axis as u32;
    n.split = split;
    n.left = left;
    n.right = right;
    me
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn brute(
        pts: &[f64],
        dim: usize,
        q: &[f64],
        k: usize,
        skip: impl Fn(u32) -> bool,
    ) -> Vec<(f64, u32)> {
        let mut all: Vec<(f64, u32)> = (0..pts.len() / dim)
            .filter(|&i| !skip(i as u32))
            .map(|i| (dist2(&pts[i * dim..(i + 1) * dim], q), i as u32))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.truncate(k);
        all
    }

    #[test]
    fn knn_matches_brute_force_with_filters_and_duplicates() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for dim in [1, 3, 5] {
            let mut pts: Vec<f64> = (0..700 * dim)
                .map(|_| rng.random_range(-50.0..50.0))
                .collect();
            // Exact duplicates, as repeated frames give.
            let copy = pts[..40 * dim].to_vec();
            pts.extend(copy);
            let tree = KdTree::new(&pts, dim);
            assert_eq!(tree.len(), 740);
            let mut out = Vec::new();
            for _ in 0..50 {
                let q: Vec<f64> = (0..dim).map(|_| rng.random_range(-60.0..60.0)).collect();
                for k in [1, 7, 30] {
                    tree.knn_into(&q, k, |id, _| id % 3 != 0, &mut out);
                    let want = brute(&pts, dim, &q, k, |id| id % 3 == 0);
                    let got_d: Vec<f64> = out.iter().map(|x| x.0).collect();
                    let want_d: Vec<f64> = want.iter().map(|x| x.0).collect();
                    assert_eq!(got_d, want_d, "dim {dim} k {k}");
                    assert!(out.iter().all(|x| x.1 % 3 != 0));
                }
                let (id, d) = tree.nearest(&q, |_, _| true).unwrap();
                assert_eq!(d, brute(&pts, dim, &q, 1, |_| false)[0].0);
                assert!(id < 740);
            }
        }
        assert!(
            KdTree::new(&[], 3)
                .nearest(&[0.0; 3], |_, _| true)
                .is_none()
        );
        assert!(
            KdTree::new(&[1.0; 30], 3)
                .nearest(&[0.0; 3], |_, _| false)
                .is_none()
        );
    }
}
