//! The sparse variational GPLVM bound (Titsias 2009's collapsed bound with
//! point latents, as GPmat's/GPy's sparse GPLVM): M inducing inputs Z, `Φ =
//! K(Z, X)`, `Q_nn = Φᵀ K_mm⁻¹ Φ`, noise `σ² = σw²`; minimised is
//! `f = (ND/2) ln 2πσ² + (D/2) ln|I + σ⁻² L⁻¹ΦΦᵀL⁻ᵀ| + ½ tr((Q_nn + σ²I)⁻¹ŶŶᵀ) +
//! (D/2σ²) tr(K_nn − Q_nn)`, an upper bound on the exact objective that
//! meets it when Z = X. Through `P = K_mm + σ⁻²ΦΦᵀ` (Woodbury) everything is
//! M×M algebra plus products with Φ: O(NM² + NMr) per evaluation instead of N³.
//! Gradients: `∂f/∂Φ`, `∂f/∂K_mm`, `∂f/∂σ²` and `∂f/∂ tr K_nn` in closed form,
//! then the kernel contractions for X, Z and θ.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::kernel::ArdBias;
use super::{Grad, Targets, strict_cholesky};
use crate::learn::error::LearnError;
use crate::learn::linalg::{log_det, spd_inverse};
use crate::learn::points::Points;

fn frob_dot(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|c| (0..a.nrows()).map(|i| a[(i, c)] * b[(i, c)]).sum::<f64>())
        .sum()
}

/// Value and gradient (with respect to X, Z and θ) of the sparse bound;
/// `jitter` is added to the diagonal of K_mm (a constant, so gradients stay exact).
pub fn objective(
    t: &Targets,
    x: &Points,
    z: &Points,
    kern: &ArdBias,
    jitter: f64,
) -> Result<(f64, Grad), LearnError> {
    let (n, m) = (x.len(), z.len());
    let d = t.d as f64;
    let (bias, s2) = (kern.bias(), kern.white());
    let se_mm = kern.se(z, z);
    let kmm = Mat::from_fn(m, m, |i, j| {
        se_mm[(i, j)] + bias + if i == j { jitter } else { 0.0 }
    });
    let se_mn = kern.se(z, x);
    let phi = Mat::from_fn(m, n, |i, j| se_mn[(i, j)] + bias);
    let lm = strict_cholesky(&kmm, "sparse GPLVM K_mm")?;
    let kmm_inv = spd_inverse(&lm);
    let c = &phi * phi.transpose(); // ΦΦᵀ
    let p = Mat::from_fn(m, m, |i, j| kmm[(i, j)] + c[(i, j)] / s2);
    let lp = strict_cholesky(&p, "sparse GPLVM K_mm + σ⁻²ΦΦᵀ")?;
    let p_inv = spd_inverse(&lp);
    let e = &phi * &t.factor; // M × r
    let h: Mat<f64> = lp.solve(&e);
    let tt = frob_dot(&h, &e);
    let s = frob_dot(&kmm_inv, &c);
    let tr_knn = n as f64 * (kern.sf2() + bias);
    let ld_p = log_det(&lp);
    let ld_m = log_det(&lm);
    let value = 0.5 * n as f64 * d * (super::LN_2PI + s2.ln())
        + 0.5 * d * (ld_p - ld_m)
        + 0.5 * t.sq_norm / s2
        - 0.5 * tt / (s2 * s2)
        + 0.5 * d * (tr_knn - s) / s2;

    let hht = &h * h.transpose();
    let diff = &p_inv - &kmm_inv;
    // ∂f/∂Φ = [Dσ⁻²(P⁻¹ − K_mm⁻¹) + σ⁻⁶HHᵀ] Φ − σ⁻⁴ H Ŷᵀ
    let left = Mat::from_fn(m, m, |i, j| {
        d / s2 * diff[(i, j)] + hht[(i, j)] / (s2 * s2 * s2)
    });
    let mut w_phi = &left * &phi;
    faer::linalg::matmul::matmul(
        w_phi.as_mut(),
        faer::Accum::Add,
        h.as_ref(),
        t.factor.transpose(),
        -1.0 / (s2 * s2),
        faer::get_global_parallelism(),
    );
    // ∂f/∂K_mm = (D/2)(P⁻¹ − K_mm⁻¹) + ½σ⁻⁴HHᵀ + (D/2σ²) K_mm⁻¹ΦΦᵀK_mm⁻¹
    let kck = &kmm_inv * &c * &kmm_inv;
    let w_mm = Mat::from_fn(m, m, |i, j| {
        0.5 * d * diff[(i, j)] + 0.5 * hht[(i, j)] / (s2 * s2) + 0.5 * d / s2 * kck[(i, j)]
    });
    let ch = &c * &h;
    let ds2 = 0.5 * n as f64 * d / s2
        - 0.5 * d / (s2 * s2) * frob_dot(&p_inv, &c)
        - 0.5 * t.sq_norm / (s2 * s2)
        + tt / (s2 * s2 * s2)
        - 0.5 * frob_dot(&h, &ch) / (s2 * s2 * s2 * s2)
        - 0.5 * d * (tr_knn - s) / (s2 * s2);
    let d_trknn = 0.5 * d / s2;

    let g_mn = kern.grad_cross(z, x, se_mn.as_ref(), w_phi.as_ref());
    let g_mm = kern.grad_cross(z, z, se_mm.as_ref(), w_mm.as_ref());
    let q = x.dim();
    let mut theta: Vec<f64> = g_mn
        .theta
        .iter()
        .zip(&g_mm.theta)
        .map(|(a, b)| a + b)
        .collect();
    theta[q] += d_trknn * n as f64 * kern.sf2();
    theta[q + 1] += d_trknn * n as f64 * bias;
    theta.push(s2 * ds2);
    let gz = &g_mn.a + &(&g_mm.a + &g_mm.b);
    Ok((
        value,
        Grad {
            x: g_mn.b,
            z: Some(gz),
            theta,
        },
    ))
}
