//! Scaled conjugate gradients (Møller 1993), as Netlab's `scg.m` — the
//! optimiser GPmat fits GPLVMs with. Conjugate directions with a
//! Levenberg–Marquardt-style scale `β` instead of a line search: each
//! iteration costs one gradient at `x + σd` (a finite-difference curvature
//! along `d`) and one evaluation at the proposed step. A failed evaluation
//! (a kernel matrix that is not positive definite) counts as a rejected
//! step, so β grows and the next step is shorter.

use super::optim::{Minimum, Stop};

/// Iteration cap and convergence tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScgSettings {
    pub max_iters: usize,
    /// Converged when a successful step moves no coordinate more than this…
    pub x_tol: f64,
    /// …and changes f by less than `f_tol · max(1, |f|)` (Netlab's
    /// `options(2)`, `options(3)`, the latter made relative).
    pub f_tol: f64,
}

impl Default for ScgSettings {
    fn default() -> Self {
        Self {
            max_iters: 1000,
            x_tol: 1e-6,
            f_tol: 1e-8,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(x: &[f64], a: f64, d: &[f64]) -> Vec<f64> {
    x.iter().zip(d).map(|(x, d)| x + a * d).collect()
}

/// Minimises `f` (value and gradient) from `x0`; `on_iter(iteration, f)` after
/// each iteration. An error of `f` at `x0` is returned.
pub fn scg<E>(
    mut f: impl FnMut(&[f64]) -> Result<(f64, Vec<f64>), E>,
    x0: &[f64],
    settings: &ScgSettings,
    on_iter: &mut dyn FnMut(usize, f64),
) -> Result<Minimum, E> {
    const SIGMA0: f64 = 1e-4;
    const BETA_MIN: f64 = 1e-15;
    const BETA_MAX: f64 = 1e100;
    let n = x0.len();
    let mut evals = 1;
    let mut x = x0.to_vec();
    let (mut f_old, mut g_new) = f(&x)?;
    let mut g_old = g_new.clone();
    let mut d: Vec<f64> = g_new.iter().map(|v| -v).collect();
    let (mut success, mut n_success) = (true, 0usize);
    let mut beta = 1.0;
    let (mut mu, mut kappa, mut theta) = (0.0, 0.0, 0.0);
    let mut iters = 0;
    let mut stop = Stop::MaxIters;
    while iters < settings.max_iters {
        iters += 1;
        if success {
            mu = dot(&d, &g_new);
            if mu >= 0.0 {
                d = g_new.iter().map(|v| -v).collect();
                mu = dot(&d, &g_new);
            }
            kappa = dot(&d, &d);
            if kappa < f64::EPSILON {
                stop = Stop::Gradient;
                break;
            }
            let sigma = SIGMA0 / kappa.sqrt();
            evals += 1;
            let Ok((_, g_plus)) = f(&axpy(&x, sigma, &d)) else {
                tracing::warn!("SCG: the curvature probe failed to evaluate; stopping");
                stop = Stop::NoProgress;
                break;
            };
            theta = d
                .iter()
                .zip(g_plus.iter().zip(&g_new))
                .map(|(d, (p, g))| d * (p - g))
                .sum::<f64>()
                / sigma;
        }
        // Make the curvature positive definite by the scale β.
        let mut delta = theta + beta * kappa;
        if delta <= 0.0 {
            delta = beta * kappa;
            beta -= theta / kappa;
        }
        let alpha = -mu / delta;
        let x_new = axpy(&x, alpha, &d);
        evals += 1;
        let trial = f(&x_new).ok().filter(|(v, _)| v.is_finite());
        // Comparison of actual and predicted reduction.
        let ratio = trial
            .as_ref()
            .map_or(-1.0, |(f_new, _)| 2.0 * (f_new - f_old) / (alpha * mu));
        let mut converged = false;
        if let (true, Some((f_new, g))) = (ratio >= 0.0, trial) {
            success = true;
            n_success += 1;
            let step = d.iter().map(|d| (alpha * d).abs()).fold(0.0, f64::max);
            converged = step < settings.x_tol
                && (f_new - f_old).abs() < settings.f_tol * f_new.abs().max(1.0);
            x = x_new;
            f_old = f_new;
            g_old = std::mem::replace(&mut g_new, g);
        } else {
            success = false;
        }
        on_iter(iters, f_old);
        if converged {
            stop = Stop::Tolerance;
            break;
        }
        if success && dot(&g_new, &g_new) == 0.0 {
            stop = Stop::Gradient;
            break;
        }
        if ratio < 0.25 {
            beta = (4.0 * beta).min(BETA_MAX);
        }
        if ratio > 0.75 {
            beta = (0.5 * beta).max(BETA_MIN);
        }
        if n_success == n {
            d = g_new.iter().map(|v| -v).collect();
            n_success = 0;
        } else if success {
            let gamma = g_old
                .iter()
                .zip(&g_new)
                .map(|(o, g)| (o - g) * g)
                .sum::<f64>()
                / mu;
            d = d.iter().zip(&g_new).map(|(d, g)| gamma * d - g).collect();
        }
    }
    Ok(Minimum {
        x,
        f: f_old,
        iters,
        evals,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_rosenbrock() {
        let f = crate::learn::optim::tests::rosenbrock;
        let s = ScgSettings {
            max_iters: 5000,
            x_tol: 1e-10,
            f_tol: 1e-14,
        };
        let m = scg(f, &[-1.2, 1.0], &s, &mut |_, _| {}).unwrap();
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{m:?}"
        );
        assert!(matches!(m.stop, Stop::Gradient | Stop::Tolerance), "{m:?}");
        let capped = ScgSettings { max_iters: 3, ..s };
        assert_eq!(
            scg(f, &[-1.2, 1.0], &capped, &mut |_, _| {}).unwrap().stop,
            Stop::MaxIters
        );
    }

    #[test]
    fn a_failed_curvature_probe_is_no_progress() {
        // Defined only at the start: the probe at x + σd fails.
        let f = crate::learn::optim::tests::only_at_3;
        let m = scg(f, &[3.0], &ScgSettings::default(), &mut |_, _| {}).unwrap();
        assert_eq!((m.stop, m.x[0]), (Stop::NoProgress, 3.0), "{m:?}");
    }

    #[test]
    fn a_failing_region_is_stepped_around() {
        // f is undefined for x < −0.5; the minimum (x = 1) lies the other way
        // but the first step from 3 overshoots past the hole's edge.
        let f = |x: &[f64]| -> Result<(f64, Vec<f64>), ()> {
            if x[0] < -0.5 {
                return Err(());
            }
            Ok(((x[0] - 1.0).powi(4), vec![4.0 * (x[0] - 1.0).powi(3)]))
        };
        let m = scg(f, &[3.0], &ScgSettings::default(), &mut |_, _| {}).unwrap();
        assert!(m.f < 1e-6, "{m:?}");
    }
}
