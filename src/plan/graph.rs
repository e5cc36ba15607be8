//! An undirected weighted graph in compressed sparse rows, its connected
//! components, and A* (Dijkstra with a zero heuristic) with per-query node
//! and edge filters: how obstacles take nodes and edges out of the graph
//! without touching it.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Adjacency of `n` nodes: the neighbours of `u` are
/// `targets[offsets[u]..offsets[u + 1]]` with the same-index `weights`.
#[derive(Debug, Clone, PartialEq)]
pub struct Csr {
    pub(super) offsets: Vec<u32>,
    pub(super) targets: Vec<u32>,
    pub(super) weights: Vec<f64>,
}

impl Csr {
    /// From undirected edges `(u, v, w)`; each is stored in both directions.
    pub fn from_edges(n: usize, edges: &[(u32, u32, f64)]) -> Self {
        let mut degree = vec![0u32; n + 1];
        for &(u, v, _) in edges {
            degree[u as usize + 1] += 1;
            degree[v as usize + 1] += 1;
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut targets = vec![0u32; edges.len() * 2];
        let mut weights = vec![0.0; edges.len() * 2];
        for &(u, v, w) in edges {
            for (a, b) in [(u, v), (v, u)] {
                let at = fill[a as usize] as usize;
                targets[at] = b;
                weights[at] = w;
                fill[a as usize] += 1;
            }
        }
        Self {
            offsets,
            targets,
            weights,
        }
    }

    pub fn node_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.targets.len() / 2
    }

    /// `(neighbour, weight)` of every edge at `u`.
    pub fn neighbours(&self, u: u32) -> impl Iterator<Item = (u32, f64)> + '_ {
        let (a, b) = (
            self.offsets[u as usize] as usize,
            self.offsets[u as usize + 1] as usize,
        );
        self.targets[a..b]
            .iter()
            .copied()
            .zip(self.weights[a..b].iter().copied())
    }

    /// Component label of every node (labels `0..count`, in order of each
    /// component's smallest node) and the number of components.
    pub fn components(&self) -> (Vec<u32>, usize) {
        let n = self.node_count();
        let mut label = vec![u32::MAX; n];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for s in 0..n {
            if label[s] != u32::MAX {
                continue;
            }
            label[s] = count;
            stack.push(s as u32);
            while let Some(u) = stack.pop() {
                for (v, _) in self.neighbours(u) {
                    if label[v as usize] == u32::MAX {
                        label[v as usize] = count;
                        stack.push(v);
                    }
                }
            }
            count += 1;
        }
        (label, count as usize)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    node: u32,
}

impl Eq for Open {}

impl Ord for Open {
    // Reversed: BinaryHeap is a max-heap and we pop the smallest f.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Shortest path from `start` to `goal` over nodes `node_ok` admits and
/// edges `edge_ok` admits, guided by the consistent heuristic `h` (a lower
/// bound of the remaining cost; `|_| 0.0` gives Dijkstra). Returns the
/// nodes from `start` to `goal` and the path's cost.
pub fn astar(
    graph: &Csr,
    start: u32,
    goal: u32,
    h: impl Fn(u32) -> f64,
    node_ok: impl Fn(u32) -> bool,
    mut edge_ok: impl FnMut(u32, u32) -> bool,
) -> Option<(Vec<u32>, f64)> {
    let n = graph.node_count();
    if !node_ok(start) || !node_ok(goal) {
        return None;
    }
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[start as usize] = 0.0;
    open.push(Open {
        f: h(start),
        g: 0.0,
        node: start,
    });
    while let Some(Open { g: gu, node: u, .. }) = open.pop() {
        if closed[u as usize] || gu > g[u as usize] {
            continue;
        }
        if u == goal {
            let mut path = vec![goal];
            let mut at = goal;
            while at != start {
                at = parent[at as usize];
                path.push(at);
            }
            path.reverse();
            return Some((path, gu));
        }
        closed[u as usize] = true;
        for (v, w) in graph.neighbours(u) {
            let gv = gu + w;
            if closed[v as usize] || gv >= g[v as usize] || !node_ok(v) || !edge_ok(u, v) {
                continue;
            }
            g[v as usize] = gv;
            parent[v as usize] = u;
            open.push(Open {
                f: gv + h(v),
                g: gv,
                node: v,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// All-pairs shortest paths by Floyd–Warshall over the filtered graph.
    fn floyd(n: usize, edges: &[(u32, u32, f64)], node_ok: impl Fn(u32) -> bool) -> Vec<Vec<f64>> {
        let mut d = vec![vec![f64::INFINITY; n]; n];
        for (i, row) in d.iter_mut().enumerate() {
            row[i] = 0.0;
        }
        for &(u, v, w) in edges {
            if node_ok(u) && node_ok(v) {
                let (u, v) = (u as usize, v as usize);
                d[u][v] = d[u][v].min(w);
                d[v][u] = d[v][u].min(w);
            }
        }
        for k in 0..n {
            for i in 0..n {
                for j in 0..n {
                    if d[i][k] + d[k][j] < d[i][j] {
                        d[i][j] = d[i][k] + d[k][j];
                    }
                }
            }
        }
        d
    }

    #[test]
    fn dijkstra_and_astar_match_brute_force_on_random_graphs() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        for trial in 0..40 {
            let n = rng.random_range(2..40usize);
            // Points in the plane; weights are distances (so the Euclidean
            // heuristic is consistent), some edges stretched to make detours pay.
            let pts: Vec<(f64, f64)> = (0..n)
                .map(|_| (rng.random_range(0.0..10.0), rng.random_range(0.0..10.0)))
                .collect();
            let dist = |a: u32, b: u32| {
                let (p, q) = (pts[a as usize], pts[b as usize]);
                ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt()
            };
            let mut edges = Vec::new();
            for _ in 0..rng.random_range(0..3 * n) {
                let (u, v) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
                if u != v {
                    edges.push((u, v, dist(u, v) * rng.random_range(1.0..3.0)));
                }
            }
            let graph = Csr::from_edges(n, &edges);
            let blocked = |v: u32| trial % 2 == 1 && v % 5 == 3;
            let d = floyd(n, &edges, |v| !blocked(v));
            let (s, t) = (0u32, (n - 1) as u32);
            for heuristic in [false, true] {
                let h = |v: u32| if heuristic { dist(v, t) } else { 0.0 };
                let got = astar(&graph, s, t, h, |v| !blocked(v), |_, _| true);
                let want = d[s as usize][t as usize];
                if blocked(s) || blocked(t) || want.is_infinite() {
                    assert!(
                        got.is_none(),
                        "trial {trial}: found a path where none exists"
                    );
                    continue;
                }
                let (path, cost) = got.expect("a path exists");
                assert!(
                    (cost - want).abs() < 1e-9,
                    "trial {trial}: {cost} vs {want}"
                );
                assert_eq!((path[0], *path.last().unwrap()), (s, t));
                // The path's own edges add up to its cost.
                let sum: f64 = path
                    .windows(2)
                    .map(|w| {
                        graph
                            .neighbours(w[0])
                            .filter(|&(v, _)| v == w[1])
                            .map(|(_, wt)| wt)
                            .fold(f64::INFINITY, f64::min)
                    })
                    .sum();
                assert!((sum - cost).abs() < 1e-9);
                assert!(path.iter().all(|&v| !blocked(v)));
            }
        }
    }

    #[test]
    fn edge_filter_forces_the_other_way_and_components_are_labelled() {
        // Square 0-1-2-3-0 plus an isolated node 4.
        let edges = [(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.5), (3, 0, 1.5)];
        let g = Csr::from_edges(5, &edges);
        let (p, c) = astar(&g, 0, 2, |_| 0.0, |_| true, |_, _| true).unwrap();
        assert_eq!((p, c), (vec![0, 1, 2], 2.0));
        let no_12 = |u: u32, v: u32| (u.min(v), u.max(v)) != (1, 2);
        let (p, c) = astar(&g, 0, 2, |_| 0.0, |_| true, no_12).unwrap();
        assert_eq!((p, c), (vec![0, 3, 2], 3.0));
        assert!(astar(&g, 0, 4, |_| 0.0, |_| true, |_, _| true).is_none());
        assert_eq!(g.components(), (vec![0, 0, 0, 0, 1], 2));
        assert_eq!(g.edge_count(), 4);
    }
}
