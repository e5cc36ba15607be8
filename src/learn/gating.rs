//! Which estimates may be acted on: the one acceptance rule that the daemon
//! applies to image goals, `visroad estimate` reports and `eval --gating`
//! measures. It lives in `learn` because the model file carries what it
//! needs (the training inputs and their spacing), and both the daemon and
//! the experiments sit above this layer.
//!
//! An estimate is refused as `Uncertain` when the model's σ exceeds
//! `daemon.max_goal_sigma_deg` on any joint, as `Unseen` when its input lies
//! farther from every training input than `daemon.max_goal_novelty` times the
//! training inputs' own median nearest-neighbour distance, and as `Ambiguous`
//! when the training pairs nearest to it in the model's input space disagree
//! with the estimate by more than `daemon.max_goal_spread_deg` (the
//! silhouettes of different poses look alike there). σ alone misses the
//! last two: the GP is confident wherever training inputs are near, even when
//! they belong to several poses.

use std::fmt;

use serde::Serialize;

use super::gp::Prediction;
use super::neighbors::{knn_graph, nearest};
use super::points::Points;
use crate::config::Config;

/// Why an estimate is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Reason {
    Uncertain,
    Unseen,
    Ambiguous,
}

/// The acceptance rule with its thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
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

    /// The verdict on measured `checks`: `None` accepts. The tests run in
    /// the order of their reasons, so a refusal names the first that fails.
    pub fn decide(&self, c: &Checks) -> Option<Refusal> {
        let refuse = |reason, measured, limit| {
            Some(Refusal {
                reason,
                measured,
                limit,
            })
        };
        // Written so that NaN refuses: no σ, or no spacing to compare with.
        if !within(c.sigma_max_deg, self.max_sigma_deg) {
            return refuse(Reason::Uncertain, c.sigma_max_deg, self.max_sigma_deg);
        }
        if !within(c.nearest, self.max_novelty * c.typical_nn) {
            return refuse(Reason::Unseen, c.novelty(), self.max_novelty);
        }
        if !within(c.spread_deg, self.max_spread_deg) {
            return refuse(Reason::Ambiguous, c.spread_deg, self.max_spread_deg);
        }
        None
    }
}

/// `value` at most `limit`; false when either is NaN, so NaN refuses.
fn within(value: f64, limit: f64) -> bool {
    value <= limit
}

/// What the rule's tests measured on one estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Checks {
    /// Largest σ of any joint (infinite when one is NaN).
    pub sigma_max_deg: f64,
    /// Distance of the input to its nearest training input.
    pub nearest: f64,
    /// The training inputs' median nearest-neighbour distance.
    pub typical_nn: f64,
    /// Largest difference, on any joint, between the estimate and one of the
    /// nearest training pairs' angles.
    pub spread_deg: f64,
}

impl Checks {
    /// The input's distance to the training inputs in units of their own spacing.
    pub fn novelty(&self) -> f64 {
        self.nearest / self.typical_nn
    }
}

/// A refusal with the figure that caused it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Refusal {
    pub reason: Reason,
    pub measured: f64,
    pub limit: f64,
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (m, l) = (self.measured, self.limit);
        match self.reason {
            Reason::Uncertain => write!(
                f,
                "the estimate's σ reaches {m:.2}° (daemon.max_goal_sigma_deg = {l}°)"
            ),
            Reason::Unseen => write!(
                f,
                "the input lies {m:.1} × the training inputs' typical spacing from every training input (daemon.max_goal_novelty = {l}): the model has not seen this view"
            ),
            Reason::Ambiguous => write!(
                f,
                "training pairs that look alike disagree with the estimate by up to {m:.1}° (daemon.max_goal_spread_deg = {l}°): the view fits several poses"
            ),
        }
    }
}

/// An estimate with what the rule measured on it and its verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Judged {
    pub prediction: Prediction,
    pub checks: Checks,
    /// `None`: the estimate may be acted on.
    pub refusal: Option<Refusal>,
}

/// The training pairs as the neighbourhood tests see them.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbourhood {
    /// Training inputs: the basis coordinates the method reads.
    inputs: Points,
    /// Their learned-joint angles, degrees.
    angles: Points,
    /// Median distance of a training input to its nearest other training input.
    typical_nn: f64,
}

impl Neighbourhood {
    /// Training inputs (their first `dims` coordinates, the ones the method
    /// reads) and their learned-joint angles; measures the inputs' spacing.
    pub fn new(train_inputs: &Points, train_angles: &Points, dims: usize) -> Self {
        let inputs = train_inputs.leading(dims.min(train_inputs.dim()));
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

    /// A neighbourhood as stored (the model file): no spacing recomputed.
    /// `None` when inputs and angles do not pair up.
    pub fn from_parts(inputs: Points, angles: Points, typical_nn: f64) -> Option<Self> {
        (inputs.len() == angles.len() && !inputs.is_empty()).then_some(Self {
            inputs,
            angles,
            typical_nn,
        })
    }

    pub fn inputs(&self) -> &Points {
        &self.inputs
    }

    pub fn typical_nn(&self) -> f64 {
        self.typical_nn
    }

    /// The input dimensions the tests compare.
    pub fn dims(&self) -> usize {
        self.inputs.dim()
    }

    /// Measures the rule's tests on an estimate `mean ± sigma` of input `y`
    /// (basis coordinates; only the first [`Self::dims`] are read).
    pub fn checks(&self, neighbours: usize, y: &[f64], mean: &[f64], sigma: &[f64]) -> Checks {
        let sigma_max_deg = sigma
            .iter()
            .map(|&s| if s.is_nan() { f64::INFINITY } else { s })
            .fold(0.0, f64::max);
        let y = &y[..y.len().min(self.inputs.dim())];
        let near = nearest(&self.inputs, y, neighbours.max(1), None);
        let nearest = near.first().map_or(f64::INFINITY, |&(_, d)| d);
        let spread_deg = near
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
        Checks {
            sigma_max_deg,
            nearest,
            typical_nn: self.typical_nn,
            spread_deg,
        }
    }

    /// The rule's verdict on an estimate `mean ± sigma` of input `y`.
    pub fn judge(&self, rule: &Rule, y: &[f64], mean: &[f64], sigma: &[f64]) -> Option<Refusal> {
        rule.decide(&self.checks(rule.neighbours, y, mean, sigma))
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

    fn reason(r: Option<Refusal>) -> Option<Reason> {
        r.map(|r| r.reason)
    }

    #[test]
    fn each_test_refuses_for_its_own_reason() {
        let h = hood();
        let r = rule();
        assert_eq!(h.typical_nn, 1.0);
        // Near pairs 0 and 1 (both 0°): accepted.
        assert_eq!(h.judge(&r, &[0.2, 0.0], &[0.5, 10.0], &[1.0, 1.0]), None);
        // A large σ: uncertain, whatever the neighbours say.
        let u = h.judge(&r, &[0.2, 0.0], &[0.5, 10.0], &[2.5, 1.0]);
        assert_eq!(reason(u), Some(Reason::Uncertain));
        assert_eq!(u.unwrap().measured, 2.5);
        // Four units from every training input (3 × the typical 1): unseen.
        let s = h.judge(&r, &[0.0, 4.0], &[0.5, 10.0], &[1.0, 1.0]);
        assert_eq!(reason(s), Some(Reason::Unseen));
        assert_eq!(s.unwrap().measured, 4.0);
        // Pairs 2, 3, 4 are nearest; pair 3 is at 40°: ambiguous.
        let a = h.judge(&r, &[3.0, 0.0], &[0.5, 10.0], &[1.0, 1.0]);
        assert_eq!(reason(a), Some(Reason::Ambiguous));
        assert_eq!(a.unwrap().measured, 39.5);
        // With one neighbour only pair 3 counts, and the estimate there
        // agrees with it.
        let one = Rule { neighbours: 1, ..r };
        assert_eq!(h.judge(&one, &[3.0, 0.0], &[40.0, 10.0], &[1.0, 1.0]), None);
    }

    #[test]
    fn nan_refuses_and_the_first_failing_test_names_the_reason() {
        let h = hood();
        let r = rule();
        // A NaN σ is uncertain even where every other test would fail too.
        let nan = h.judge(&r, &[3.0, 9.0], &[0.5, 10.0], &[f64::NAN, 1.0]);
        assert_eq!(reason(nan), Some(Reason::Uncertain));
        assert!(nan.unwrap().measured.is_infinite());
        // Far and among disagreeing pairs: unseen comes first.
        assert_eq!(
            reason(h.judge(&r, &[3.0, 9.0], &[0.5, 10.0], &[1.0, 1.0])),
            Some(Reason::Unseen)
        );
        // No spacing to compare with (a single training input): unseen.
        let lone = Neighbourhood::new(
            &Points::from_rows(&[vec![0.0, 0.0]]),
            &Points::from_rows(&[vec![0.0, 0.0]]),
            2,
        );
        assert!(lone.typical_nn().is_nan());
        assert_eq!(
            reason(lone.judge(&r, &[0.0, 0.0], &[0.0, 0.0], &[0.1, 0.1])),
            Some(Reason::Unseen)
        );
    }

    #[test]
    fn only_the_leading_input_dimensions_are_compared() {
        let inputs: Vec<Vec<f64>> = (0..6).map(|i| vec![i as f64, 100.0 * i as f64]).collect();
        let angles: Vec<Vec<f64>> = (0..6).map(|i| vec![i as f64]).collect();
        let h = Neighbourhood::new(&Points::from_rows(&inputs), &Points::from_rows(&angles), 1);
        assert_eq!((h.dims(), h.typical_nn()), (1, 1.0));
        // The second coordinate (far off) is not read.
        let c = h.checks(2, &[2.0, -1e6], &[2.0], &[0.1]);
        assert_eq!((c.nearest, c.spread_deg), (0.0, 1.0));
    }

    #[test]
    fn the_refusal_names_its_key_and_figure() {
        let text = Refusal {
            reason: Reason::Ambiguous,
            measured: 21.04,
            limit: 15.0,
        }
        .to_string();
        assert!(text.contains("21.0°"), "{text}");
        assert!(text.contains("daemon.max_goal_spread_deg = 15°"), "{text}");
    }
}
