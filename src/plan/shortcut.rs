//! Shortcutting: drop intermediate vertices of a valid polyline while the
//! direct move that replaces them is valid. Greedy from the start: from each
//! kept vertex, jump to the farthest later vertex it reaches by a valid
//! straight move. By the triangle inequality the result is never longer.

/// Indices of the vertices of `path` to keep (first and last always).
/// `free(a, b)` says whether the straight move a → b is valid; moves between
/// consecutive vertices are taken as valid without asking.
pub fn shortcut(path: &[Vec<f64>], mut free: impl FnMut(&[f64], &[f64]) -> bool) -> Vec<usize> {
    if path.is_empty() {
        return Vec::new();
    }
    let last = path.len() - 1;
    let mut keep = vec![0];
    let mut i = 0;
    while i < last {
        let next = (i + 2..=last)
            .rev()
            .find(|&j| free(&path[i], &path[j]))
            .unwrap_or(i + 1);
        keep.push(next);
        i = next;
    }
    keep
}

/// Length of a polyline under `dist`.
pub fn length(path: &[Vec<f64>], dist: impl Fn(&[f64], &[f64]) -> f64) -> f64 {
    path.windows(2).map(|w| dist(&w[0], &w[1])).sum()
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
            let free = |a: &[f64], b: &[f64]| {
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
                assert!(w[1] == w[0] + 1 || free(&path[w[0]], &path[w[1]]));
            }
        }
        let straight: Vec<Vec<f64>> = (0..5).map(|i| vec![i as f64 * 3.0, 1.0]).collect();
        assert_eq!(shortcut(&straight, |_, _| true), vec![0, 4]);
        assert_eq!(shortcut(&straight, |_, _| false), vec![0, 1, 2, 3, 4]);
    }
}
