//! k-means for the report's roadmap: k-means++ seeding from a seeded
//! generator, then Lloyd iterations until no assignment changes (or a cap).
//! The assignment step queries a kd-tree over the centroids, so one
//! iteration over 3645 points and 729 clusters costs about a millisecond.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::kdtree::{KdTree, dist2};
use super::par::par_map;

/// The result of k-means over `n` points.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// `k * dim` centroid coordinates.
    pub centroids: Vec<f64>,
    /// Cluster of each point.
    pub assignment: Vec<u32>,
    /// Lloyd iterations run.
    pub iterations: usize,
    /// Whether the last iteration changed no assignment.
    pub converged: bool,
}

/// Coordinates above this could square to infinity, and k-means++ cannot
/// draw from an infinite total.
const MAX_COORD: f64 = 1.0e150;

/// Clusters `points` (`dim` coordinates each) into at most `k` clusters:
/// fewer when there are fewer distinct points. Points with a coordinate
/// above [`MAX_COORD`] are clustered scaled by a power of two (exactly, so
/// the clusters are the same) and their centroids scaled back; non-finite
/// coordinates give some clustering, never a panic.
pub fn kmeans(points: &[f64], dim: usize, k: usize, max_iterations: usize, seed: u64) -> KMeans {
    let largest = points
        .iter()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if largest <= MAX_COORD {
        return lloyd(points, dim, k, max_iterations, seed);
    }
    let scale = 2f64.powi(MAX_COORD.log2().floor() as i32 - largest.log2().ceil() as i32);
    let scaled: Vec<f64> = points.iter().map(|x| x * scale).collect();
    let mut km = lloyd(&scaled, dim, k, max_iterations, seed);
    km.centroids.iter_mut().for_each(|c| *c /= scale);
    km
}

/// k-means++ seeding, then Lloyd iterations.
fn lloyd(points: &[f64], dim: usize, k: usize, max_iterations: usize, seed: u64) -> KMeans {
    let n = points.len() / dim;
    let p = |i: usize| &points[i * dim..(i + 1) * dim];
    let mut centroids = seed_plus_plus(points, dim, k, seed);
    let k = centroids.len() / dim;
    let mut assignment = vec![u32::MAX; n];
    let mut iterations = 0;
    let mut converged = n == 0;
    while iterations < max_iterations && !converged {
        iterations += 1;
        let tree = KdTree::new(&centroids, dim);
        // No nearest centroid only for a point with a NaN coordinate.
        let nearest = par_map(n, |i| tree.nearest(p(i), |_, _| true).map_or(0, |c| c.0));
        converged = nearest == assignment;
        assignment = nearest;
        let mut sums = vec![0.0; k * dim];
        let mut counts = vec![0usize; k];
        for (i, &c) in assignment.iter().enumerate() {
            counts[c as usize] += 1;
            for (s, x) in sums[c as usize * dim..].iter_mut().zip(p(i)) {
                *s += x;
            }
        }
        for c in 0..k {
            if counts[c] == 0 {
                // An empty cluster takes the point farthest from its centroid.
                let far = (0..n)
                    .filter(|&i| counts[assignment[i] as usize] > 1)
                    .max_by(|&a, &b| {
                        let da = dist2(p(a), &centroids[assignment[a] as usize * dim..][..dim]);
                        let db = dist2(p(b), &centroids[assignment[b] as usize * dim..][..dim]);
                        da.total_cmp(&db).then(b.cmp(&a))
                    });
                if let Some(i) = far {
                    counts[assignment[i] as usize] -= 1;
                    for (s, x) in sums[assignment[i] as usize * dim..].iter_mut().zip(p(i)) {
                        *s -= x;
                    }
                    assignment[i] = c as u32;
                    counts[c] = 1;
                    sums[c * dim..(c + 1) * dim].copy_from_slice(p(i));
                    converged = false;
                }
            }
            if counts[c] > 0 {
                for d in 0..dim {
                    centroids[c * dim + d] = sums[c * dim + d] / counts[c] as f64;
                }
            }
        }
    }
    KMeans {
        centroids,
        assignment,
        iterations,
        converged,
    }
}

/// k-means++: the first centre uniformly, each next one with probability
/// proportional to the squared distance to the nearest centre so far.
/// Stops early when every point coincides with a centre.
fn seed_plus_plus(points: &[f64], dim: usize, k: usize, seed: u64) -> Vec<f64> {
    let n = points.len() / dim;
    if n == 0 || k == 0 {
        return Vec::new();
    }
    let p = |i: usize| &points[i * dim..(i + 1) * dim];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let first = rng.random_range(0..n);
    let mut centroids = p(first).to_vec();
    let mut d2: Vec<f64> = (0..n).map(|i| dist2(p(i), p(first))).collect();
    let mut total: f64 = d2.iter().sum();
    while centroids.len() / dim < k {
        if !(total > 0.0 && total.is_finite()) {
            break;
        }
        let mut r = rng.random_range(0.0..total);
        let mut pick = n - 1;
        for (i, &d) in d2.iter().enumerate() {
            if r < d {
                pick = i;
                break;
            }
            r -= d;
        }
        if d2[pick] == 0.0 {
            // Rounding ran past the end: take the last point still uncovered.
            pick = d2.iter().rposition(|&d| d > 0.0).expect("total > 0");
        }
        centroids.extend_from_slice(p(pick));
        let c = p(pick);
        total = 0.0;
        for (i, d) in d2.iter_mut().enumerate() {
            *d = d.min(dist2(p(i), c));
            total += *d;
        }
    }
    centroids
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_well_separated_blobs_and_is_reproducible() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let centres = [[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [100.0, 100.0]];
        let mut pts = Vec::new();
        for c in &centres {
            for _ in 0..50 {
                pts.push(c[0] + rng.random_range(-3.0..3.0));
                pts.push(c[1] + rng.random_range(-3.0..3.0));
            }
        }
        let km = kmeans(&pts, 2, 4, 100, 9);
        assert!(km.converged);
        // Each blob is one cluster.
        for b in 0..4 {
            let c = km.assignment[b * 50];
            assert!(km.assignment[b * 50..(b + 1) * 50].iter().all(|&a| a == c));
        }
        let mut distinct = km.assignment.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), 4);
        // Centroids are the blob means.
        for (i, &a) in km.assignment.iter().enumerate().step_by(50) {
            let blob = i / 50;
            let (mx, my) = (0..50).fold((0.0, 0.0), |(x, y), j| {
                (
                    x + pts[(blob * 50 + j) * 2] / 50.0,
                    y + pts[(blob * 50 + j) * 2 + 1] / 50.0,
                )
            });
            assert!((km.centroids[a as usize * 2] - mx).abs() < 1e-9);
            assert!((km.centroids[a as usize * 2 + 1] - my).abs() < 1e-9);
        }
        assert_eq!(kmeans(&pts, 2, 4, 100, 9), km);
    }

    #[test]
    fn huge_and_non_finite_coordinates_do_not_panic() {
        // Squared distances of 1e200 overflow: the points are clustered scaled.
        let pts = [0.0, 1.0, 1e200, 1e200 + 1e185, -1e300, 1.7e308];
        let km = kmeans(&pts, 1, 4, 50, 5);
        assert_eq!(km.centroids.len(), 4);
        assert!(km.centroids.iter().all(|c| c.is_finite()), "{km:?}");
        assert_eq!(km.assignment[0], km.assignment[1]);
        assert_eq!(km.assignment[2], km.assignment[3]);
        assert_ne!(km.assignment[0], km.assignment[2]);
        for bad in [f64::INFINITY, f64::NAN] {
            let km = kmeans(&[0.0, 1.0, bad, 5.0], 1, 3, 10, 1);
            assert_eq!(km.assignment.len(), 4);
        }
    }

    #[test]
    fn lloyd_never_increases_the_objective_and_fewer_distinct_points_give_fewer_clusters() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let pts: Vec<f64> = (0..900).map(|_| rng.random_range(0.0..10.0)).collect();
        let cost = |km: &KMeans| -> f64 {
            (0..300)
                .map(|i| {
                    let c = km.assignment[i] as usize;
                    dist2(&pts[i * 3..i * 3 + 3], &km.centroids[c * 3..c * 3 + 3])
                })
                .sum()
        };
        let mut prev = f64::INFINITY;
        for iters in 1..8 {
            let c = cost(&kmeans(&pts, 3, 20, iters, 1));
            assert!(c <= prev + 1e-9, "{iters}: {c} > {prev}");
            prev = c;
        }
        let dup: Vec<f64> = [1.0, 2.0, 3.0].iter().cycle().take(30).copied().collect();
        let km = kmeans(&dup, 1, 10, 10, 3);
        assert_eq!(km.centroids.len(), 3);
        assert!(km.converged);
    }
}
