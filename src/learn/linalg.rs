//! Dense linear-algebra helpers on top of faer: a Cholesky factorisation
//! that adds jitter (with a logged warning) instead of failing or returning
//! garbage, and symmetric eigen-decomposition ordered the way reducers use it.

use faer::linalg::solvers::Llt;
use faer::{Mat, MatRef, Side};

use super::error::LearnError;

/// Cholesky factor of `k`; when `k` is not numerically positive definite,
/// retries with growing diagonal jitter (1e-10 … 1e-3 of the mean diagonal)
/// and logs the amount used. Returns the factor and the jitter added.
pub fn cholesky(k: MatRef<'_, f64>, what: &str) -> Result<(Llt<f64>, f64), LearnError> {
    if let Ok(l) = k.llt(Side::Lower) {
        return Ok((l, 0.0));
    }
    let n = k.nrows();
    let mean_diag = (0..n).map(|i| k[(i, i)]).sum::<f64>() / n.max(1) as f64;
    let base = if mean_diag.is_finite() && mean_diag > 0.0 {
        mean_diag
    } else {
        1.0
    };
    let mut jitter = 1e-10 * base;
    let mut kj = k.to_owned();
    while jitter <= 1e-3 * base {
        for i in 0..n {
            kj[(i, i)] = k[(i, i)] + jitter;
        }
        if let Ok(l) = kj.llt(Side::Lower) {
            tracing::warn!(
                what,
                jitter,
                "matrix not positive definite: added jitter to its diagonal"
            );
            return Ok((l, jitter));
        }
        jitter *= 10.0;
    }
    Err(LearnError::NotPositiveDefinite {
        what: what.into(),
        jitter: jitter / 10.0,
    })
}

/// Inverse of a symmetric positive definite matrix from its factor.
pub fn spd_inverse(l: &Llt<f64>) -> Mat<f64> {
    use faer::linalg::solvers::DenseSolveCore;
    l.inverse()
}

/// Eigenvalues (ascending) and eigenvectors (columns) of symmetric `a`.
pub fn sym_eigen(a: MatRef<'_, f64>, what: &str) -> Result<(Vec<f64>, Mat<f64>), LearnError> {
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| LearnError::Decomposition { what: what.into() })?;
    let s = evd.S().column_vector();
    let values = (0..a.nrows()).map(|i| s[i]).collect();
    Ok((values, evd.U().to_owned()))
}

/// `log|K|` from its Cholesky factor.
pub fn log_det(l: &Llt<f64>) -> f64 {
    let f = l.L();
    2.0 * (0..f.nrows()).map(|i| f[(i, i)].ln()).sum::<f64>()
}
