//! How well a set of learned-joint configurations covers the learned ranges:
//! the joint-space distance from a configuration to the nearest of a set.
//! The `cover` tour of `dataset synth` steers by it, and `dataset coverage`
//! reports it between a training and a test set, since a learned estimator
//! is only as good as its nearest training poses are near.

/// Learned-joint configurations (degrees), stored flat for a tight scan.
#[derive(Debug, Clone)]
pub struct PoseSet {
    dim: usize,
    flat: Vec<f64>,
}

impl PoseSet {
    /// An empty set of `dim`-joint configurations.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            flat: Vec::new(),
        }
    }

    /// The set of `poses`, each of `dim` joints.
    pub fn from_poses<'a>(dim: usize, poses: impl IntoIterator<Item = &'a [f64]>) -> Self {
        let mut set = Self::new(dim);
        for q in poses {
            set.push(q);
        }
        set
    }

    pub fn len(&self) -> usize {
        self.flat.len() / self.dim.max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.flat.is_empty()
    }

    pub fn push(&mut self, q: &[f64]) {
        assert_eq!(q.len(), self.dim, "pose of the wrong number of joints");
        self.flat.extend_from_slice(q);
    }

    /// Euclidean distance (degrees) from `q` to the nearest pose of the set,
    /// or `cap` when none is nearer (also for an empty set).
    pub fn nearest(&self, q: &[f64], cap: f64) -> f64 {
        let mut best = cap * cap;
        for p in self.flat.chunks_exact(self.dim) {
            let d: f64 = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            best = best.min(d);
        }
        best.sqrt()
    }
}

/// Distances from each test pose to its nearest training pose.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CoverageStats {
    pub mean_deg: f64,
    pub median_deg: f64,
    pub p90_deg: f64,
    pub max_deg: f64,
}

/// The nearest-training-pose distance of every pose in `test`, summarised;
/// `None` when either set is empty.
pub fn coverage(train: &PoseSet, test: &PoseSet) -> Option<CoverageStats> {
    if train.is_empty() || test.is_empty() {
        return None;
    }
    let mut d: Vec<f64> = test
        .flat
        .chunks_exact(test.dim)
        .map(|q| train.nearest(q, f64::INFINITY))
        .collect();
    d.sort_by(f64::total_cmp);
    let at = |f: f64| d[((d.len() - 1) as f64 * f).round() as usize];
    Some(CoverageStats {
        mean_deg: d.iter().sum::<f64>() / d.len() as f64,
        median_deg: at(0.5),
        p90_deg: at(0.9),
        max_deg: d[d.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_is_the_smallest_euclidean_distance_capped() {
        let set = PoseSet::from_poses(2, [[0.0, 0.0].as_slice(), &[3.0, 4.0], &[10.0, 0.0]]);
        assert_eq!(set.len(), 3);
        assert!((set.nearest(&[3.0, 5.0], f64::INFINITY) - 1.0).abs() < 1e-12);
        assert!((set.nearest(&[6.0, 8.0], f64::INFINITY) - 5.0).abs() < 1e-12);
        assert_eq!(set.nearest(&[50.0, 50.0], 7.0), 7.0);
        assert_eq!(PoseSet::new(2).nearest(&[0.0, 0.0], 2.5), 2.5);
    }

    #[test]
    fn coverage_summarises_the_test_distances() {
        let train = PoseSet::from_poses(1, [[0.0].as_slice()]);
        let test: Vec<[f64; 1]> = (1..=10).map(|k| [k as f64]).collect();
        let test = PoseSet::from_poses(1, test.iter().map(|q| q.as_slice()));
        let s = coverage(&train, &test).unwrap();
        assert!((s.mean_deg - 5.5).abs() < 1e-12);
        assert_eq!(s.max_deg, 10.0);
        assert_eq!(s.p90_deg, 9.0);
        assert!(s.median_deg == 5.0 || s.median_deg == 6.0);
        assert!(coverage(&PoseSet::new(1), &test).is_none());
    }
}
