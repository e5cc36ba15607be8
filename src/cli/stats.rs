//! Summary statistics of benchmark samples.

/// Median and 95th percentile (nearest rank) of `samples`, in the samples' unit.
pub fn p50_p95(samples: &mut [f64]) -> (f64, f64) {
    if samples.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    samples.sort_by(f64::total_cmp);
    let rank =
        |p: f64| samples[((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1];
    (rank(0.5), rank(0.95))
}

#[cfg(test)]
mod tests {
    use super::p50_p95;

    #[test]
    fn percentiles_by_nearest_rank() {
        let mut s: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(p50_p95(&mut s), (50.0, 95.0));
        assert_eq!(p50_p95(&mut [3.0]), (3.0, 3.0));
        assert!(p50_p95(&mut []).0.is_nan());
    }
}
