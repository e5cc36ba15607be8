//! Which estimates the daemon may act on, and how well that choice separates
//! good estimates from wrong ones on a test split.
//!
//! A goal is refused as `Uncertain` when the model's σ exceeds
//! `daemon.max_goal_sigma_deg` on any joint, as `Unseen` when its input lies
//! farther from every training input than `daemon.max_goal_novelty` times the
//! training inputs' own median nearest-neighbour distance, and as `Ambiguous`
//! when the training pairs nearest to it in the model's input space disagree
//! with the estimate by more than `daemon.max_goal_spread_deg` (the
//! silhouettes of different poses look alike there). σ alone misses the
//! last two: the GP is confident wherever training inputs are near, even when
//! they belong to several poses.

use serde::Serialize;

use crate::config::Config;
use crate::learn::Points;
use crate::learn::neighbors::{knn_graph, nearest};

use super::score::Scored;
use super::task_space::{p95, tip_errors_mm};

/// Why a goal is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Refusal {
    Uncertain,
    Unseen,
    Ambiguous,
}

/// The acceptance rule with its thresholds.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    pub max_sigma_deg: f64,
    pub neighbours: usize,
    pub max_spread_deg: f64,
    pub max_novelty: f64,
}

impl Rule {
    pub fn from_config(cfg: &Config) -> Self {
        let d = &cfg.daemon;
        Self {
            max_sigma_deg: d.max_goal_sigma_deg,
            neighbours: d.goal_neighbours,
            max_spread_deg: d.max_goal_spread_deg,
            max_novelty: d.max_goal_novelty,
        }
    }
}

/// The training pairs as the neighbourhood tests see them.
pub struct Neighbourhood {
    inputs: Points,
    angles: Points,
    /// Median distance of a training input to its nearest other training input.
    typical_nn: f64,
}

impl Neighbourhood {
    /// Training inputs (their first `dims` coordinates, the ones the method
    /// reads) and their learned-joint angles.
    pub fn new(train_inputs: &Points, train_angles: &Points, dims: usize) -> Self {
        let dims = dims.min(train_inputs.dim());
        let rows: Vec<Vec<f64>> = train_inputs.rows().map(|r| r[..dims].to_vec()).collect();
        let inputs = Points::from_rows(&rows);
        let mut nn: Vec<f64> = knn_graph(&inputs, 1)
            .iter()
            .filter_map(|n| n.first().map(|&(_, d)| d))
            .collect();
        nn.sort_by(f64::total_cmp);
        let typical_nn = nn.get(nn.len() / 2).copied().unwrap_or(f64::NAN);
        Self {
            inputs,
            angles: train_angles.clone(),
            typical_nn,
        }
    }

    /// The rule's verdict on an estimate `mean ± sigma` of input `y`.
    pub fn judge(&self, rule: &Rule, y: &[f64], mean: &[f64], sigma: &[f64]) -> Option<Refusal> {
        if sigma.iter().any(|&s| s.is_nan() || s > rule.max_sigma_deg) {
            return Some(Refusal::Uncertain);
        }
        let y = &y[..y.len().min(self.inputs.dim())];
        let near = nearest(&self.inputs, y, rule.neighbours.max(1), None);
        let Some(&(_, d0)) = near.first() else {
            return Some(Refusal::Unseen);
        };
        // False for NaN: no spacing to compare with counts as unseen.
        let familiar = d0 <= rule.max_novelty * self.typical_nn;
        if !familiar {
            return Some(Refusal::Unseen);
        }
        let spread = near
            .iter()
            .map(|&(i, _)| {
                self.angles
                    .row(i)
                    .iter()
                    .zip(mean)
                    .map(|(a, m)| (a - m).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        (spread > rule.max_spread_deg).then_some(Refusal::Ambiguous)
    }
}

/// How the rule did on one method's test pairs.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Gating {
    /// Share of the pairs with a joint error above 5° that were refused.
    pub refused_of_err_gt5: f64,
    /// Share of the pairs with every joint error below 1° that were refused.
    pub refused_of_err_lt1: f64,
    /// Accepted pairs with a joint error above 5° (the rule's misses).
    pub accepted_err_gt5: usize,
    /// Accepted pairs.
    pub accepted: usize,
    /// Pairs judged.
    pub pairs: usize,
    /// Worst joint error of an accepted pair.
    pub accepted_max_deg: f64,
    /// 95th percentile of the tool-tip error of the accepted pairs, in mm.
    pub tip_mm_p95: f64,
    /// Refusals by reason.
    pub uncertain: usize,
    pub unseen: usize,
    pub ambiguous: usize,
}

/// Judges every test pair of `s` and sums up.
pub fn gate(cfg: &Config, rule: &Rule, hood: &Neighbourhood, s: &Scored) -> Gating {
    let verdicts: Vec<Option<Refusal>> = (0..s.pred.len())
        .map(|k| hood.judge(rule, &s.input[k], &s.pred[k], &s.sigma[k]))
        .collect();
    summarize(cfg, s, &verdicts)
}

fn summarize(cfg: &Config, s: &Scored, verdicts: &[Option<Refusal>]) -> Gating {
    let worst: Vec<f64> = s
        .truth
        .iter()
        .zip(&s.pred)
        .map(|(t, p)| {
            t.iter()
                .zip(p)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let share = |pick: &dyn Fn(f64) -> bool| {
        let (mut n, mut refused) = (0usize, 0usize);
        for (e, v) in worst.iter().zip(verdicts) {
            if pick(*e) {
                n += 1;
                refused += usize::from(v.is_some());
            }
        }
        if n == 0 {
            0.0
        } else {
            refused as f64 / n as f64
        }
    };
    let accepted: Vec<usize> = (0..verdicts.len())
        .filter(|&k| verdicts[k].is_none())
        .collect();
    let tips = tip_errors_mm(
        cfg,
        &accepted
            .iter()
            .map(|&k| s.truth[k].clone())
            .collect::<Vec<_>>(),
        &accepted
            .iter()
            .map(|&k| s.pred[k].clone())
            .collect::<Vec<_>>(),
    );
    let count = |r: Refusal| verdicts.iter().filter(|v| **v == Some(r)).count();
    Gating {
        refused_of_err_gt5: share(&|e| e > 5.0),
        refused_of_err_lt1: share(&|e| e < 1.0),
        accepted_err_gt5: accepted.iter().filter(|&&k| worst[k] > 5.0).count(),
        accepted: accepted.len(),
        pairs: verdicts.len(),
        accepted_max_deg: accepted.iter().map(|&k| worst[k]).fold(0.0, f64::max),
        tip_mm_p95: p95(&tips),
        uncertain: count(Refusal::Uncertain),
        unseen: count(Refusal::Unseen),
        ambiguous: count(Refusal::Ambiguous),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hood() -> Neighbourhood {
        // Inputs on a line, one unit apart; pairs 0..4 at waist 0° except
        // pair 3, which shows another pose (40°) that looks alike; 5..9 at 40°.
        let inputs: Vec<Vec<f64>> = (0..10).map(|i| vec![i as f64, 0.0]).collect();
        let mut angles: Vec<Vec<f64>> = (0..10)
            .map(|i| vec![if i < 5 { 0.0 } else { 40.0 }, 10.0])
            .collect();
        angles[3] = vec![40.0, 10.0];
        Neighbourhood::new(&Points::from_rows(&inputs), &Points::from_rows(&angles), 2)
    }

    fn rule() -> Rule {
        Rule {
            max_sigma_deg: 2.0,
            neighbours: 3,
            max_spread_deg: 5.0,
            max_novelty: 3.0,
        }
    }

    #[test]
    fn each_test_refuses_for_its_own_reason() {
        let h = hood();
        let r = rule();
        assert_eq!(h.typical_nn, 1.0);
        // Near pairs 0 and 1 (both 0°): accepted.
        assert_eq!(h.judge(&r, &[0.2, 0.0], &[0.5, 10.0], &[1.0, 1.0]), None);
        // A large σ: uncertain, whatever the neighbours say.
        assert_eq!(
            h.judge(&r, &[0.2, 0.0], &[0.5, 10.0], &[2.5, 1.0]),
            Some(Refusal::Uncertain)
        );
        // Four units from every training input (3 × the typical 1): unseen.
        assert_eq!(
            h.judge(&r, &[0.0, 4.0], &[0.5, 10.0], &[1.0, 1.0]),
            Some(Refusal::Unseen)
        );
        // Pairs 2, 3, 4 are nearest; pair 3 is at 40°: ambiguous.
        assert_eq!(
            h.judge(&r, &[3.0, 0.0], &[0.5, 10.0], &[1.0, 1.0]),
            Some(Refusal::Ambiguous)
        );
    }

    #[test]
    fn the_report_counts_misses_and_false_refusals() {
        let cfg = Config::embedded().unwrap();
        let s = Scored {
            truth: vec![vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]],
            pred: vec![
                vec![0.5, 0.0, 0.0],
                vec![6.0, 0.0, 0.0],
                vec![7.0, 0.0, 0.0],
                vec![0.2, 0.0, 0.0],
            ],
            sigma: vec![vec![1.0; 3]; 4],
            latent: vec![vec![]; 4],
            input: vec![vec![]; 4],
        };
        let verdicts = [
            None,
            Some(Refusal::Ambiguous),
            None,
            Some(Refusal::Uncertain),
        ];
        let g = summarize(&cfg, &s, &verdicts);
        assert_eq!(g.refused_of_err_gt5, 0.5);
        assert_eq!(g.refused_of_err_lt1, 0.5);
        assert_eq!((g.accepted, g.accepted_err_gt5, g.pairs), (2, 1, 4));
        assert_eq!(g.accepted_max_deg, 7.0);
        assert_eq!((g.uncertain, g.ambiguous, g.unseen), (1, 1, 0));
        assert!(g.tip_mm_p95 > 0.0);
    }
}
