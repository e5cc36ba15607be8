//! Errors where the user sees them: the tool tip. A waist error at a
//! vertical pose moves the tip little, a shoulder error at full reach a lot;
//! forward kinematics of the true and the estimated angles (the joints not
//! learned at their configured values) gives the tip distance in mm.

use serde::Serialize;

use crate::config::Config;
use crate::kinematics::forward;

/// Tool-tip distance between each true and estimated learned-joint vector, in mm.
pub fn tip_errors_mm(cfg: &Config, truth: &[Vec<f64>], pred: &[Vec<f64>]) -> Vec<f64> {
    let tip = |learned: &[f64]| forward(&cfg.arm, &cfg.arm.full_joints(learned)).tip;
    truth
        .iter()
        .zip(pred)
        .map(|(t, p)| 1000.0 * (tip(t) - tip(p)).norm())
        .collect()
}

/// The 95th percentile (nearest rank) of `v`; NaN when empty.
pub fn p95(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n => s[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1],
    }
}

/// Tool-tip errors of one method over a test split.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TipErrors {
    pub tip_mm_mean: f64,
    pub tip_mm_p95: f64,
    pub tip_mm_max: f64,
}

impl TipErrors {
    pub fn of(cfg: &Config, truth: &[Vec<f64>], pred: &[Vec<f64>]) -> Self {
        let e = tip_errors_mm(cfg, truth, pred);
        Self {
            tip_mm_mean: e.iter().sum::<f64>() / e.len().max(1) as f64,
            tip_mm_p95: p95(&e),
            tip_mm_max: e.iter().copied().fold(0.0, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shoulder_error_at_reach_moves_the_tip_more_than_a_waist_error_upright() {
        let cfg = Config::embedded().unwrap();
        let n = cfg.n_learned();
        let upright = vec![0.0; n];
        let mut waist = upright.clone();
        waist[0] = 2.0;
        let mut reach = upright.clone();
        reach[1] = 80.0;
        let mut reach_off = reach.clone();
        reach_off[1] = 82.0;
        let e = tip_errors_mm(&cfg, &[upright, reach], &[waist, reach_off]);
        // Upright, the waist turns the tip about the vertical axis: only the
        // tool's offset by the fixed wrist pitch moves.
        assert!(e[0] < 3.0, "2° of waist upright: {e:?}");
        assert!(e[1] > 5.0 * e[0], "2° of shoulder at reach: {e:?}");
    }

    #[test]
    fn p95_is_the_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(p95(&v), 95.0);
        assert_eq!(p95(&[3.0]), 3.0);
        assert!(p95(&[]).is_nan());
    }
}
