//! The report's Table 3.1 figures for one method on a test set: absolute
//! errors in degrees over all test points and learned joints (mean, min,
//! max, standard deviation), per-joint means, and the calibration of σ
//! (share of errors within 1σ and 2σ; a Gaussian would give 68 % and 95 %).

use serde::Serialize;

use super::calibration::Calibration;

/// Accuracy and speed of one method.
#[derive(Debug, Clone, Serialize)]
pub struct MethodReport {
    pub name: String,
    pub mean_deg: f64,
    pub min_deg: f64,
    pub max_deg: f64,
    pub std_deg: f64,
    pub per_joint_mean_deg: Vec<f64>,
    pub coverage_1sigma: f64,
    pub coverage_2sigma: f64,
    /// The same shares with the method's own σ, when the reported σ is
    /// calibrated ([`crate::learn::calibration`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub raw_coverage_1sigma: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub raw_coverage_2sigma: Option<f64>,
    /// Reducer + GP (or kNN) fitting time; null for a loaded model.
    pub fit_s: Option<f64>,
    pub transform_us_per_sample: f64,
    pub predict_us_per_sample: f64,
}

/// Errors of predictions `pred` (with `sigma`) against `truth`, all N × joints row-major.
pub fn summarize(
    name: &str,
    truth: &[Vec<f64>],
    pred: &[Vec<f64>],
    sigma: &[Vec<f64>],
) -> MethodReport {
    let joints = truth.first().map_or(0, Vec::len);
    let mut all = Vec::new();
    let mut per_joint = vec![0.0; joints];
    for (t, p) in truth.iter().zip(pred) {
        for j in 0..joints {
            let e = (t[j] - p[j]).abs();
            all.push(e);
            per_joint[j] += e;
        }
    }
    let [in1, in2] = Calibration::default().coverages(truth, pred, sigma);
    let n = all.len().max(1) as f64;
    let mean = all.iter().sum::<f64>() / n;
    let var = all.iter().map(|e| (e - mean) * (e - mean)).sum::<f64>() / n;
    MethodReport {
        name: name.into(),
        mean_deg: mean,
        min_deg: all.iter().copied().fold(f64::INFINITY, f64::min),
        max_deg: all.iter().copied().fold(0.0, f64::max),
        std_deg: var.sqrt(),
        per_joint_mean_deg: per_joint
            .iter()
            .map(|s| s / truth.len().max(1) as f64)
            .collect(),
        coverage_1sigma: in1,
        coverage_2sigma: in2,
        raw_coverage_1sigma: None,
        raw_coverage_2sigma: None,
        fit_s: None,
        transform_us_per_sample: 0.0,
        predict_us_per_sample: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::summarize;

    #[test]
    fn table_figures_by_hand() {
        let truth = vec![vec![0.0, 10.0], vec![1.0, 1.0]];
        let pred = vec![vec![1.0, 13.0], vec![1.0, 0.0]];
        let sigma = vec![vec![2.0, 2.0], vec![0.5, 0.5]];
        let r = summarize("x", &truth, &pred, &sigma);
        // Errors 1, 3, 0, 1.
        assert!((r.mean_deg - 1.25).abs() < 1e-12);
        assert_eq!((r.min_deg, r.max_deg), (0.0, 3.0));
        assert!((r.std_deg - (1.1875f64).sqrt()).abs() < 1e-12);
        assert_eq!(r.per_joint_mean_deg, vec![0.5, 2.0]);
        // Within 1σ: 1 ≤ 2 and 0 ≤ 0.5, not 3 > 2 nor 1 > 0.5 → 2 of 4;
        // within 2σ: also 3 ≤ 4 and 1 ≤ 1 → 4 of 4.
        assert_eq!((r.coverage_1sigma, r.coverage_2sigma), (0.5, 1.0));
    }
}
