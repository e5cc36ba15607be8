//! The report's roadmap: every training configuration is a node of a
//! complete directed graph, and the weight of edge i → j is the rank of j's
//! cluster in the list of all clusters sorted by centroid distance from i's
//! cluster (i's own cluster first, rank 1; ties by cluster index). The
//! centroids live in whatever space the points were clustered in: weighted
//! joint angles or image vectors (`plan.report_space`).
//!
//! The 13 M edges are never materialised. Every node of a cluster has the
//! same outgoing weights, so a shortest node path never needs two nodes of
//! one cluster (except a direct hop between two of the same cluster, rank 1)
//! and its cost is the shortest rank-sum path over the clusters. Dijkstra
//! therefore runs over the k clusters with the k x k rank table (dense,
//! O(k²): 0.5 M relaxations for k = 729), and the caller picks, for each
//! cluster on the way, which of its equally cheap nodes to visit.

use super::kdtree::dist2;
use super::kmeans::{KMeans, kmeans};
use super::par::par_map;

/// Clusters, their rank table and members.
#[derive(Debug, Clone)]
pub struct ReportGraph {
    dim: usize,
    /// `k * dim` centroid coordinates (weighted joint space or image vectors).
    centroids: Vec<f64>,
    /// Cluster of each node.
    assignment: Vec<u32>,
    /// `rank[a * k + b]`: rank of cluster b seen from cluster a (1-based).
    rank: Vec<u16>,
    members: Vec<Vec<u32>>,
}

/// Cluster pairs a query may not hop between.
pub struct Forbidden {
    k: usize,
    bits: Vec<u64>,
}

impl Forbidden {
    pub fn new(k: usize) -> Self {
        Self {
            k,
            bits: vec![0; (k * k).div_ceil(64)],
        }
    }

    pub fn insert(&mut self, a: u32, b: u32) {
        let i = a as usize * self.k + b as usize;
        self.bits[i / 64] |= 1 << (i % 64);
    }

    fn contains(&self, a: usize, b: usize) -> bool {
        let i = a * self.k + b;
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }
}

impl ReportGraph {
    /// k-means of `points` (`dim` coordinates each) into at most
    /// `k` clusters, then the rank table. Returns the graph and the k-means
    /// run (iterations, convergence) for reporting.
    pub fn build(
        points: &[f64],
        dim: usize,
        k: usize,
        max_iterations: usize,
        seed: u64,
    ) -> (Self, KMeans) {
        let km = kmeans(points, dim, k, max_iterations, seed);
        let graph = Self::from_parts(dim, km.centroids.clone(), km.assignment.clone())
            .expect("k-means output is consistent");
        (graph, km)
    }

    /// From stored centroids and assignment, checked for consistency.
    pub fn from_parts(
        dim: usize,
        centroids: Vec<f64>,
        assignment: Vec<u32>,
    ) -> Result<Self, String> {
        if dim == 0 || !centroids.len().is_multiple_of(dim) {
            return Err(format!(
                "{} centroid coordinates do not divide into {dim}-joint centroids",
                centroids.len()
            ));
        }
        let k = centroids.len() / dim;
        if k > u16::MAX as usize {
            return Err(format!("{k} clusters exceed the rank table's {}", u16::MAX));
        }
        if centroids.iter().any(|c| !c.is_finite()) {
            return Err("a centroid coordinate is not finite".into());
        }
        let mut members = vec![Vec::new(); k];
        for (i, &c) in assignment.iter().enumerate() {
            members
                .get_mut(c as usize)
                .ok_or_else(|| format!("node {i} is assigned to cluster {c} of {k}"))?
                .push(i as u32);
        }
        let c = |a: usize| &centroids[a * dim..(a + 1) * dim];
        // Sort keys: squared distances are non-negative, so their bit
        // patterns order like the values; the own cluster goes first.
        let rows = par_map(k, |a| {
            let mut order: Vec<(u64, u32)> = (0..k)
                .map(|b| {
                    let d = dist2(c(a), c(b));
                    let key = if b == a { 0 } else { d.to_bits() + 1 };
                    (key, b as u32)
                })
                .collect();
            order.sort_unstable();
            let mut row = vec![0u16; k];
            for (r, &(_, b)) in order.iter().enumerate() {
                row[b as usize] = (r + 1) as u16;
            }
            row
        });
        let rank = rows.concat();
        Ok(Self {
            dim,
            centroids,
            assignment,
            rank,
            members,
        })
    }

    pub fn clusters(&self) -> usize {
        self.members.len()
    }

    pub fn centroids(&self) -> &[f64] {
        &self.centroids
    }

    pub fn assignment(&self) -> &[u32] {
        &self.assignment
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn cluster_of(&self, node: u32) -> u32 {
        self.assignment[node as usize]
    }

    pub fn members(&self, cluster: u32) -> &[u32] {
        &self.members[cluster as usize]
    }

    /// Weight of the directed edge `i → j`.
    pub fn weight(&self, i: u32, j: u32) -> u32 {
        let k = self.clusters();
        self.rank[self.cluster_of(i) as usize * k + self.cluster_of(j) as usize] as u32
    }

    /// The cheapest cluster sequence for a node path `s → … → t`: the first
    /// entry is s's cluster, the last t's, each step one edge of the node
    /// graph. `passable[c]` says whether cluster c has a node a path may
    /// visit; `forbidden` cluster pairs are not hopped between. Returns the
    /// sequence and its total rank.
    pub fn cluster_path(
        &self,
        s: u32,
        t: u32,
        passable: &[bool],
        forbidden: Option<&Forbidden>,
    ) -> Option<(Vec<u32>, u64)> {
        let k = self.clusters();
        let (cs, ct) = (self.cluster_of(s) as usize, self.cluster_of(t) as usize);
        if s == t {
            return Some((vec![cs as u32], 0));
        }
        // dist[c]: cheapest cost of arriving at a node of c; SOURCE marks a
        // first hop from s. Clusters a path cannot enter start settled.
        const SOURCE: u32 = u32::MAX;
        let mut dist = vec![u32::MAX; k];
        let mut prev = vec![SOURCE; k];
        let mut settled: Vec<bool> = (0..k).map(|c| !(passable[c] || c == ct)).collect();
        let relax = |u: usize, base: u32, dist: &mut [u32], prev: &mut [u32]| {
            let row = &self.rank[u * k..(u + 1) * k];
            let from = if base == 0 { SOURCE } else { u as u32 };
            // A settled cluster has dist <= base < base + rank: never improved.
            match forbidden {
                None => {
                    for (b, &r) in row.iter().enumerate() {
                        let via = base + r as u32;
                        if via < dist[b] {
                            dist[b] = via;
                            prev[b] = from;
                        }
                    }
                }
                Some(f) => {
                    for (b, &r) in row.iter().enumerate() {
                        let via = base + r as u32;
                        if via < dist[b] && !f.contains(u, b) {
                            dist[b] = via;
                            prev[b] = from;
                        }
                    }
                }
            }
        };
        relax(cs, 0, &mut dist, &mut prev);
        loop {
            let mut u = usize::MAX;
            let mut best = u32::MAX;
            for c in 0..k {
                if !settled[c] && dist[c] < best {
                    best = dist[c];
                    u = c;
                }
            }
            if u == usize::MAX {
                return None;
            }
            if u == ct {
                break;
            }
            settled[u] = true;
            if passable[u] {
                relax(u, best, &mut dist, &mut prev);
            }
        }
        let mut seq = vec![ct as u32];
        let mut at = ct;
        while prev[at] != SOURCE {
            at = prev[at] as usize;
            seq.push(at as u32);
        }
        seq.push(cs as u32);
        seq.reverse();
        Some((seq, dist[ct] as u64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Four 1-D clusters with centroids at 0, 1, 3 and 7 (in that index order).
    fn line() -> ReportGraph {
        // Nodes 0,1 in cluster 0; 2 in 1; 3,4 in 2; 5 in 3.
        ReportGraph::from_parts(1, vec![0.0, 1.0, 3.0, 7.0], vec![0, 0, 1, 2, 2, 3]).unwrap()
    }

    #[test]
    fn rank_weights_of_a_hand_checked_example() {
        let g = line();
        // From the cluster at 0: itself 1, then 1 (d 1), 3 (d 3), 7 (d 7).
        // From 1: itself, then 0 (d 1), 3 (d 2), 7 (d 6).
        // From 3: itself, then 1 (d 2), 0 (d 3), 7 (d 4).
        // From 7: itself, then 3 (d 4), 1 (d 6), 0 (d 7).
        let want = [[1, 2, 3, 4], [2, 1, 3, 4], [3, 2, 1, 4], [4, 3, 2, 1]];
        let rep = [0u32, 2, 3, 5];
        for a in 0..4 {
            for b in 0..4 {
                assert_eq!(g.weight(rep[a], rep[b]), want[a][b], "{a} -> {b}");
            }
        }
        // Directed: 1 → 7 is rank 4, 7 → 1 rank 3.
        assert_eq!((g.weight(2, 5), g.weight(5, 2)), (4, 3));
        // Two nodes of one cluster: rank 1 both ways.
        assert_eq!((g.weight(0, 1), g.weight(1, 0)), (1, 1));
        // Equal distances are broken by cluster index: from 1, clusters at 0 and 2 are both 1 away.
        let tie = ReportGraph::from_parts(1, vec![0.0, 1.0, 2.0], vec![0, 1, 2]).unwrap();
        assert_eq!((tie.weight(1, 0), tie.weight(1, 2)), (2, 3));
        // Node 0 → node 5: direct costs 4; via 1 costs 2 + 4; via 3 costs 3 + 4.
        let all = [true; 4];
        assert_eq!(g.cluster_path(0, 5, &all, None), Some((vec![0, 3], 4)));
        assert_eq!(g.cluster_path(3, 4, &all, None), Some((vec![2, 2], 1)));
        assert_eq!(g.cluster_path(3, 3, &all, None), Some((vec![2], 0)));
        let mut f = Forbidden::new(4);
        f.insert(0, 3);
        assert_eq!(
            g.cluster_path(0, 5, &all, Some(&f)),
            Some((vec![0, 1, 3], 6))
        );
        assert!(ReportGraph::from_parts(1, vec![0.0], vec![1]).is_err());
    }

    /// Dijkstra over the explicit complete node graph, O(n²).
    fn node_dijkstra(g: &ReportGraph, s: u32, t: u32, ok: &[bool]) -> Option<u64> {
        let n = ok.len();
        let mut dist = vec![u64::MAX; n];
        let mut done = vec![false; n];
        dist[s as usize] = 0;
        loop {
            let u = (0..n)
                .filter(|&v| !done[v] && dist[v] < u64::MAX)
                .min_by_key(|&v| dist[v])?;
            if u == t as usize {
                return Some(dist[u]);
            }
            done[u] = true;
            for v in 0..n {
                if v != u && ok[v] && !done[v] {
                    dist[v] = dist[v].min(dist[u] + g.weight(u as u32, v as u32) as u64);
                }
            }
        }
    }

    #[test]
    fn cluster_dijkstra_equals_node_dijkstra_on_random_instances() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
        for trial in 0..60 {
            let n = rng.random_range(2..60usize);
            let k = rng.random_range(1..=n.min(12));
            let pts: Vec<f64> = (0..n * 2).map(|_| rng.random_range(0.0..10.0)).collect();
            let (g, _) = ReportGraph::build(&pts, 2, k, 50, trial);
            let ok: Vec<bool> = (0..n).map(|_| rng.random_bool(0.7)).collect();
            let (s, t) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
            let mut ok = ok;
            ok[s as usize] = true;
            ok[t as usize] = true;
            let passable: Vec<bool> = (0..g.clusters() as u32)
                .map(|c| g.members(c).iter().any(|&m| ok[m as usize]))
                .collect();
            let want = node_dijkstra(&g, s, t, &ok);
            let got = g.cluster_path(s, t, &passable, None);
            assert_eq!(got.as_ref().map(|x| x.1), want, "trial {trial}");
            let (seq, cost) = got.unwrap();
            let sum: u64 = seq
                .windows(2)
                .map(|w| g.rank[w[0] as usize * g.clusters() + w[1] as usize] as u64)
                .sum();
            assert_eq!(sum, cost);
            if seq.len() > 2 {
                assert!(seq[1..seq.len() - 1].iter().all(|&c| passable[c as usize]));
            }
        }
    }
}
