//! Shortcutting: drop intermediate vertices of a valid polyline while the
//! direct move that replaces them is valid. Greedy from the start: from each
//! kept vertex, jump to the farthest later vertex it reaches by a valid
//! straight move. By the triangle inequality the result is never longer.
//!
//! The judge of a move is told which stretch of the polyline it would
//! replace, not only its ends, so it can refuse a move that strays from
//! that stretch ([`deviation`]).

/// Indices of the vertices of `path` to keep (first and last always).
/// `free(i, j)` says whether the straight move from vertex `i` to vertex
/// `j` is valid, in place of the stretch `path[i..=j]`; moves between
/// consecutive vertices are taken as valid without asking.
pub fn shortcut(path: &[Vec<f64>], mut free: impl FnMut(usize, usize) -> bool) -> Vec<usize> {
    if path.is_empty() {
        return Vec::new();
    }
    let last = path.len() - 1;
    let mut keep = vec![0];
    let mut i = 0;
    while i < last {
        let next = (i + 2..=last).rev().find(|&j| free(i, j)).unwrap_or(i + 1);
        keep.push(next);
        i = next;
    }
    keep
}

/// Length of a polyline under `dist`.
pub fn length(path: &[Vec<f64>], dist: impl Fn(&[f64], &[f64]) -> f64) -> f64 {
    path.windows(2).map(|w| dist(&w[0], &w[1])).sum()
}

/// How far the polyline `stretch` strays from the straight move between its
/// ends: the largest Euclidean distance (weighted coordinates give the
/// weighted metric) of an inner vertex from that segment; 0 without inner
/// vertices. It bounds the distance both ways: the points within d of a
/// segment form a convex set, so the whole stretch lies within d of the
/// move; and the stretch's projection onto the move runs continuously from
/// one end to the other, so every point of the move lies within d of the
/// stretch.
pub fn deviation(stretch: &[Vec<f64>]) -> f64 {
    let [a, inner @ .., b] = stretch else {
        return 0.0;
    };
    let ab2: f64 = a.iter().zip(b).map(|(x, y)| (y - x).powi(2)).sum();
    inner
        .iter()
        .map(|p| {
            let t = if ab2 > 0.0 {
                let dot: f64 = a
                    .iter()
                    .zip(b)
                    .zip(p)
                    .map(|((x, y), q)| (y - x) * (q - x))
                    .sum();
                (dot / ab2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            a.iter()
                .zip(b)
                .zip(p)
                .map(|((x, y), q)| (x + (y - x) * t - q).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    use crate::plan::kdtree::dist as euclid;

    #[test]
    fn never_lengthens_and_keeps_the_ends() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        for _ in 0..300 {
            let n = rng.random_range(1..25);
            let path: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..3).map(|_| rng.random_range(-90.0..90.0)).collect())
                .collect();
            // Moves crossing the wall x = 0 above y = 20 are invalid.
            let free = |i: usize, j: usize| {
                let (a, b) = (&path[i], &path[j]);
                if a[0].signum() == b[0].signum() {
                    return true;
                }
                let t = a[0] / (a[0] - b[0]);
                a[1] + (b[1] - a[1]) * t <= 20.0
            };
            let keep = shortcut(&path, free);
            assert_eq!(keep[0], 0);
            assert_eq!(*keep.last().unwrap(), n - 1);
            assert!(keep.windows(2).all(|w| w[0] < w[1]));
            let short: Vec<Vec<f64>> = keep.iter().map(|&i| path[i].clone()).collect();
            assert!(length(&short, euclid) <= length(&path, euclid) + 1e-9);
            for w in keep.windows(2) {
                assert!(w[1] == w[0] + 1 || free(w[0], w[1]));
            }
        }
        let straight: Vec<Vec<f64>> = (0..5).map(|i| vec![i as f64 * 3.0, 1.0]).collect();
        assert_eq!(shortcut(&straight, |_, _| true), vec![0, 4]);
        assert_eq!(shortcut(&straight, |_, _| false), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn the_judge_sees_the_stretch_a_move_replaces() {
        // A detour up to y = 10 and back: a move may skip it only while the
        // judge accepts its deviation from the stretch.
        let path: Vec<Vec<f64>> = [
            [0.0, 0.0],
            [5.0, 10.0],
            [10.0, 10.0],
            [15.0, 0.0],
            [20.0, 0.0],
        ]
        .iter()
        .map(|p| p.to_vec())
        .collect();
        assert_eq!(deviation(&path[..2]), 0.0);
        assert!((deviation(&path[..4]) - 10.0).abs() < 1e-12);
        // (10, 10) projects a quarter along (5, 10) → (15, 0), to (7.5, 7.5).
        assert!((deviation(&path[1..4]) - 2.5 * 2.0f64.sqrt()).abs() < 1e-12);
        assert_eq!(
            shortcut(&path, |i, j| deviation(&path[i..=j]) <= 20.0),
            vec![0, 4]
        );
        let tight = shortcut(&path, |i, j| deviation(&path[i..=j]) <= 1.0);
        assert_eq!(tight, vec![0, 1, 2, 3, 4]);
        // Past its end a vertex counts by its distance to that end.
        let back = [vec![0.0, 0.0], vec![-3.0, 4.0], vec![10.0, 0.0]];
        assert!((deviation(&back) - 5.0).abs() < 1e-12);
    }
}
