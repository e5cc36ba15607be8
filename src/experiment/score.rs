//! Scoring a fitted method on the test part: every test pair predicted, the
//! two online steps (basis projection + reduction, regression) timed.

use std::time::Instant;

use crate::learn::metrics::{MethodReport, summarize};
use crate::learn::{Basis, Method};

use super::split::Part;

/// One method's per-test-pair results.
pub struct Scored {
    pub truth: Vec<Vec<f64>>,
    pub pred: Vec<Vec<f64>>,
    pub sigma: Vec<Vec<f64>>,
    pub latent: Vec<Vec<f64>>,
    /// The basis coordinates the method read.
    pub input: Vec<Vec<f64>>,
}

/// Predicts every test pair (timing the two steps) and scores the method.
pub fn score(
    name: &str,
    m: &dyn Method,
    basis: &Basis,
    test: &Part,
) -> anyhow::Result<(MethodReport, Scored)> {
    let idx = &test.pairs;
    let (mut t_transform, mut t_predict) = (0.0, 0.0);
    let mut s = Scored {
        truth: idx
            .iter()
            .map(|&k| test.dataset.angles(k).to_vec())
            .collect(),
        pred: Vec::with_capacity(idx.len()),
        sigma: Vec::with_capacity(idx.len()),
        latent: Vec::with_capacity(idx.len()),
        input: Vec::with_capacity(idx.len()),
    };
    for &k in idx {
        let t0 = Instant::now();
        let y = basis.project_first(test.features.row(k), m.inputs_used())?;
        let x = m.transform(&y)?;
        let t1 = Instant::now();
        let p = m.predict_latent(&x)?;
        t_transform += (t1 - t0).as_secs_f64();
        t_predict += t1.elapsed().as_secs_f64();
        s.pred.push(p.mean);
        s.sigma.push(p.sigma);
        s.latent.push(x);
        s.input.push(y);
    }
    let mut r = summarize(name, &s.truth, &s.pred, &s.sigma);
    let n = idx.len().max(1) as f64;
    r.transform_us_per_sample = 1e6 * t_transform / n;
    r.predict_us_per_sample = 1e6 * t_predict / n;
    Ok((r, s))
}
