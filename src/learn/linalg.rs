//! Dense linear-algebra helpers on top of faer: a Cholesky factorisation
//! that adds jitter (with a logged warning) instead of failing or returning
//! garbage, and symmetric eigen-decomposition ordered the way reducers use it.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::solvers::Llt;
use faer::{Mat, MatRef, Par, Side};

use super::error::LearnError;
use super::points::clear_upper_simd_state;

/// Cholesky factor of `k`; when `k` is not numerically positive definite,
/// retries with growing diagonal jitter (1e-10 … 1e-3 of the mean diagonal)
/// and logs the amount used. Returns the factor and the jitter added.
pub fn cholesky(k: MatRef<'_, f64>, what: &str) -> Result<(Llt<f64>, f64), LearnError> {
    with_jitter(k, what, |m| m.llt(Side::Lower).ok())
}

/// Like [`cholesky`] for a small matrix, on the calling thread: the lower
/// triangle of the result is the factor (the upper one is left as it was).
/// Per-sample factorisations use it: handing a 64 × 64 matrix to the thread
/// pool costs more than the factorisation and would load every core.
pub fn cholesky_seq(k: MatRef<'_, f64>, what: &str) -> Result<(Mat<f64>, f64), LearnError> {
    with_jitter(k, what, |m| {
        let mut l = m.to_owned();
        let par = Par::Seq;
        let mut buf = MemBuffer::new(cholesky_in_place_scratch::<f64>(
            l.nrows(),
            par,
            Default::default(),
        ));
        cholesky_in_place(
            l.as_mut(),
            Default::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .ok()?;
        clear_upper_simd_state();
        Some(l)
    })
}

/// `factor(k)`, or on failure `factor` of `k` with the jitter ladder of
/// [`cholesky`] on its diagonal.
fn with_jitter<T>(
    k: MatRef<'_, f64>,
    what: &str,
    mut factor: impl FnMut(MatRef<'_, f64>) -> Option<T>,
) -> Result<(T, f64), LearnError> {
    if let Some(l) = factor(k) {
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
        if let Some(l) = factor(kj.as_ref()) {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> Mat<f64> {
        let a = Mat::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0);
        let mut k = &a * a.transpose();
        for i in 0..n {
            k[(i, i)] += 0.5;
        }
        k
    }

    #[test]
    fn the_sequential_factor_equals_the_pooled_one_without_jitter() {
        let k = spd(40);
        let (pooled, j0) = cholesky(k.as_ref(), "test").unwrap();
        let (seq, j1) = cholesky_seq(k.as_ref(), "test").unwrap();
        assert_eq!((j0, j1), (0.0, 0.0));
        let l = pooled.L();
        for i in 0..40 {
            for j in 0..=i {
                assert!((l[(i, j)] - seq[(i, j)]).abs() < 1e-12, "({i},{j})");
            }
        }
    }

    #[test]
    fn a_singular_matrix_gets_jitter_not_garbage() {
        let v = Mat::from_fn(5, 1, |i, _| i as f64 + 1.0);
        let k = &v * v.transpose();
        let (l, jitter) = cholesky_seq(k.as_ref(), "rank one").unwrap();
        assert!(jitter > 0.0);
        assert!((0..5).all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0));
    }
}
