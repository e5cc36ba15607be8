//! The exact GPLVM objective (Lawrence 2005), to be minimised:
//! `f = (D/2) ln|K| + ½ tr(K⁻¹ Ŷ Ŷᵀ) + (ND/2) ln 2π`, the negative log
//! likelihood of the centred targets, where `Ŷ` (N × r) is a factor with
//! `ŶŶᵀ = YYᵀ` and `D` the true number of target columns. With
//! `G = ∂f/∂K = ½(D K⁻¹ − K⁻¹ŶŶᵀK⁻¹)` every gradient is one contraction of
//! `G` with the kernel's derivatives. Costs ~2N³ (Cholesky and inverse) per
//! evaluation, so it is used for small N; the sparse bound above that.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::kernel::ArdBias;
use super::{Grad, Targets, strict_cholesky};
use crate::learn::error::LearnError;
use crate::learn::linalg::{log_det, spd_inverse};
use crate::learn::points::Points;

/// Value and gradient of the exact objective at latent points `x`.
pub fn objective(t: &Targets, x: &Points, kern: &ArdBias) -> Result<(f64, Grad), LearnError> {
    let n = x.len();
    let d = t.d as f64;
    let se = kern.se(x, x);
    let (bias, white) = (kern.bias(), kern.white());
    let k = Mat::from_fn(n, n, |i, j| {
        se[(i, j)] + bias + if i == j { white } else { 0.0 }
    });
    let l = strict_cholesky(&k, "GPLVM kernel matrix")?;
    drop(k);
    let zy: Mat<f64> = l.solve(&t.factor);
    let fit: f64 = (0..t.factor.ncols())
        .map(|c| (0..n).map(|i| t.factor[(i, c)] * zy[(i, c)]).sum::<f64>())
        .sum();
    let value = 0.5 * d * log_det(&l) + 0.5 * fit + 0.5 * n as f64 * d * super::LN_2PI;
    let mut g = spd_inverse(&l);
    g *= faer::Scale(0.5 * d);
    faer::linalg::matmul::matmul(
        g.as_mut(),
        faer::Accum::Add,
        zy.as_ref(),
        zy.transpose(),
        -0.5,
        faer::get_global_parallelism(),
    );
    let cg = kern.grad_cross(x, x, se.as_ref(), g.as_ref());
    let mut theta = cg.theta;
    theta.push(white * (0..n).map(|i| g[(i, i)]).sum::<f64>());
    Ok((
        value,
        Grad {
            x: &cg.a + &cg.b,
            z: None,
            theta,
        },
    ))
}
