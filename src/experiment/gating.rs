//! How well the acceptance rule ([`crate::learn::gating`], the one the
//! daemon applies) separates good estimates from wrong ones on a test split.

use serde::Serialize;

use crate::config::Config;
use crate::learn::gating::{Neighbourhood, Reason, Rule};

use super::score::Scored;
use super::task_space::{p95, tip_errors_mm};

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
    let verdicts: Vec<Option<Reason>> = (0..s.pred.len())
        .map(|k| {
            hood.judge(rule, &s.input[k], &s.pred[k], &s.sigma[k])
                .map(|r| r.reason)
        })
        .collect();
    summarize(cfg, s, &verdicts)
}

fn summarize(cfg: &Config, s: &Scored, verdicts: &[Option<Reason>]) -> Gating {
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
    let count = |r: Reason| verdicts.iter().filter(|v| **v == Some(r)).count();
    Gating {
        refused_of_err_gt5: share(&|e| e > 5.0),
        refused_of_err_lt1: share(&|e| e < 1.0),
        accepted_err_gt5: accepted.iter().filter(|&&k| worst[k] > 5.0).count(),
        accepted: accepted.len(),
        pairs: verdicts.len(),
        accepted_max_deg: accepted.iter().map(|&k| worst[k]).fold(0.0, f64::max),
        tip_mm_p95: p95(&tips),
        uncertain: count(Reason::Uncertain),
        unseen: count(Reason::Unseen),
        ambiguous: count(Reason::Ambiguous),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let verdicts = [None, Some(Reason::Ambiguous), None, Some(Reason::Uncertain)];
        let g = summarize(&cfg, &s, &verdicts);
        assert_eq!(g.refused_of_err_gt5, 0.5);
        assert_eq!(g.refused_of_err_lt1, 0.5);
        assert_eq!((g.accepted, g.accepted_err_gt5, g.pairs), (2, 1, 4));
        assert_eq!(g.accepted_max_deg, 7.0);
        assert_eq!((g.uncertain, g.ambiguous, g.unseen), (1, 1, 0));
        assert!(g.tip_mm_p95 > 0.0);
    }
}
