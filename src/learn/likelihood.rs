//! The GP log marginal likelihood and its gradient with respect to the log
//! hyperparameters, for m outputs sharing one kernel:
//! `L = −½ Σ_c y_cᵀ K⁻¹ y_c − (m/2) ln|K| − (mN/2) ln 2π`,
//! `∂L/∂θ_p = ½ tr((A Aᵀ − m K⁻¹) ∂K/∂θ_p)` with `A = K⁻¹ Y`.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::error::LearnError;
use super::kernel::SeKernel;
use super::linalg::{cholesky, log_det, spd_inverse};
use super::points::Points;

/// Log marginal likelihood of outputs `y` (N×m) at inputs `x` and its gradient.
pub fn log_marginal(
    kernel: &SeKernel,
    x: &Points,
    y: &Points,
) -> Result<(f64, Vec<f64>), LearnError> {
    let n = x.len();
    let m = y.dim();
    let k = kernel.matrix(x);
    let (l, _) = cholesky(k.as_ref(), "GP kernel matrix (likelihood)")?;
    let ym = y.to_mat();
    let a: Mat<f64> = l.solve(&ym);
    let fit: f64 = (0..n)
        .map(|i| (0..m).map(|c| ym[(i, c)] * a[(i, c)]).sum::<f64>())
        .sum();
    let value = -0.5 * fit
        - 0.5 * m as f64 * log_det(&l)
        - 0.5 * (m * n) as f64 * (2.0 * std::f64::consts::PI).ln();
    let mut w = spd_inverse(&l);
    let scale = -(m as f64);
    for j in 0..n {
        for i in 0..n {
            w[(i, j)] *= scale;
        }
    }
    faer::linalg::matmul::matmul(
        w.as_mut(),
        faer::Accum::Add,
        a.as_ref(),
        a.transpose(),
        1.0,
        faer::get_global_parallelism(),
    );
    let grad = kernel
        .grad_traces(x, w.as_ref())
        .into_iter()
        .map(|g| 0.5 * g)
        .collect();
    Ok((value, grad))
}
