//! How well the acceptance rule ([`crate::learn::gating`], the one the
//! daemon applies) separates good estimates from wrong ones on a test split.

use serde::Serialize;

use crate::config::Config;
use crate::learn::gating::{Checks, Neighbourhood, Reason, Rule};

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
    /// The rule with all three limits scaled together, from the strictest
    /// to the most lenient: what share it refuses against the worst error
    /// it lets through.
    pub curve: Vec<CurvePoint>,
}

/// The rule with its limits (σ, novelty, spread) multiplied by `limit_factor`.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct CurvePoint {
    pub limit_factor: f64,
    /// Share of the pairs refused.
    pub refused: f64,
    /// Worst joint error of an accepted pair (0 when none is accepted).
    pub worst_accepted_deg: f64,
}

/// Points of the curve drawn from the pairs' critical factors.
const CURVE_POINTS: usize = 100;

/// Judges every test pair of `s` and sums up.
pub fn gate(cfg: &Config, rule: &Rule, hood: &Neighbourhood, s: &Scored) -> Gating {
    let checks: Vec<Checks> = (0..s.pred.len())
        .map(|k| hood.checks(rule.neighbours, &s.input[k], &s.pred[k], &s.sigma[k]))
        .collect();
    let verdicts: Vec<Option<Reason>> = checks
        .iter()
        .map(|c| rule.decide(c).map(|r| r.reason))
        .collect();
    let factors: Vec<f64> = checks.iter().map(|c| critical_factor(rule, c)).collect();
    let mut g = summarize(cfg, s, &verdicts);
    g.curve = curve(&factors, &worst_errors(s));
    g
}

/// The smallest factor on the rule's limits at which it accepts `c`
/// (infinite when it never does: a NaN σ or spacing).
fn critical_factor(rule: &Rule, c: &Checks) -> f64 {
    // f64::max would drop a NaN; the rule refuses on one.
    [
        c.sigma_max_deg / rule.max_sigma_deg,
        c.novelty() / rule.max_novelty,
        c.spread_deg / rule.max_spread_deg,
    ]
    .into_iter()
    .map(|f| if f.is_nan() { f64::INFINITY } else { f })
    .fold(0.0, f64::max)
}

/// The refusal curve over pairs with critical `factors` and worst errors `worst`.
fn curve(factors: &[f64], worst: &[f64]) -> Vec<CurvePoint> {
    let mut order: Vec<usize> = (0..factors.len())
        .filter(|&k| factors[k].is_finite())
        .collect();
    order.sort_by(|&a, &b| factors[a].total_cmp(&factors[b]));
    let n = factors.len().max(1) as f64;
    let step = order.len().div_ceil(CURVE_POINTS).max(1);
    let mut out = Vec::new();
    let mut worst_so_far = 0.0f64;
    for (i, &k) in order.iter().enumerate() {
        worst_so_far = worst_so_far.max(worst[k]);
        let last_of_tie = order.get(i + 1).is_none_or(|&j| factors[j] > factors[k]);
        if last_of_tie && ((i + 1) % step == 0 || i + 1 == order.len()) {
            out.push(CurvePoint {
                limit_factor: factors[k],
                refused: 1.0 - (i + 1) as f64 / n,
                worst_accepted_deg: worst_so_far,
            });
        }
    }
    out
}

/// Each pair's largest joint error.
fn worst_errors(s: &Scored) -> Vec<f64> {
    s.truth
        .iter()
        .zip(&s.pred)
        .map(|(t, p)| {
            t.iter()
                .zip(p)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

fn summarize(cfg: &Config, s: &Scored, verdicts: &[Option<Reason>]) -> Gating {
    let worst = worst_errors(s);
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
        curve: Vec::new(),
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

    #[test]
    fn the_curve_trades_refusals_for_the_worst_accepted_error() {
        // Critical factors 0.5, 1, 2, never; errors 1°, 7°, 3°, 9°.
        let c = curve(&[0.5, 1.0, 2.0, f64::INFINITY], &[1.0, 7.0, 3.0, 9.0]);
        let got: Vec<(f64, f64, f64)> = c
            .iter()
            .map(|p| (p.limit_factor, p.refused, p.worst_accepted_deg))
            .collect();
        assert_eq!(got, [(0.5, 0.75, 1.0), (1.0, 0.5, 7.0), (2.0, 0.25, 7.0)]);
        let rule = Rule {
            max_sigma_deg: 2.0,
            neighbours: 4,
            max_spread_deg: 10.0,
            max_novelty: 5.0,
        };
        let checks = Checks {
            sigma_max_deg: 1.0,
            nearest: 6.0,
            typical_nn: 2.0,
            spread_deg: 4.0,
        };
        assert_eq!(
            critical_factor(&rule, &checks),
            0.6,
            "novelty 3 of 5 decides"
        );
        let nan = Checks {
            typical_nn: f64::NAN,
            ..checks
        };
        assert_eq!(critical_factor(&rule, &nan), f64::INFINITY);
    }
}
