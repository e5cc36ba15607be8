//! L-BFGS minimisation, unconstrained or inside box bounds. Bounds are enforced by a smooth
//! change of variables, `θ = lo + (hi − lo)·sigmoid(u)`, so the unconstrained
//! two-loop recursion runs on `u` and gradients follow by the chain rule;
//! a backtracking (Armijo) line search treats a failed evaluation (e.g. a
//! kernel matrix that is not positive definite) as "step too long".

/// Iteration limits and tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsSettings {
    pub max_iters: usize,
    /// Pairs of correction vectors kept.
    pub memory: usize,
    /// Stop when the largest |∂f/∂u| falls below this.
    pub grad_tol: f64,
    /// Stop when an iteration improves f by less than `f_tol · max(1, |f|)`.
    pub f_tol: f64,
}

impl Default for LbfgsSettings {
    fn default() -> Self {
        Self {
            max_iters: 100,
            memory: 10,
            grad_tol: 1e-6,
            f_tol: 1e-10,
        }
    }
}

/// Why a minimisation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// It ran its iteration cap.
    MaxIters,
    /// The gradient (or the search direction) vanished.
    Gradient,
    /// An iteration changed the objective (and, for SCG, the point) by less
    /// than the tolerances.
    Tolerance,
    /// No trial step decreased the objective: before the cap and without
    /// meeting a tolerance, so the point is not known to be a minimum.
    NoProgress,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::MaxIters => "iteration cap",
            Self::Gradient => "gradient vanished",
            Self::Tolerance => "change below tolerance",
            Self::NoProgress => "no step decreased the objective",
        })
    }
}

/// The result of a minimisation.
#[derive(Debug, Clone)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub f: f64,
    pub iters: usize,
    pub evals: usize,
    pub stop: Stop,
}

struct Box_<'a> {
    lo: &'a [f64],
    hi: &'a [f64],
}

impl Box_<'_> {
    fn to_theta(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.lo.iter().zip(self.hi))
            .map(|(u, (lo, hi))| lo + (hi - lo) / (1.0 + (-u).exp()))
            .collect()
    }

    fn to_u(&self, theta: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.lo.iter().zip(self.hi))
            .map(|(t, (lo, hi))| {
                // Starts on a bound would sit at u = ±∞: pull them inside.
                let p = ((t - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
                (p / (1.0 - p)).ln()
            })
            .collect()
    }

    /// dθ/du at θ.
    fn jacobian(&self, theta: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.lo.iter().zip(self.hi))
            .map(|(t, (lo, hi))| (t - lo) * (hi - t) / (hi - lo))
            .collect()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `f` (value and gradient with respect to θ) inside `lo ≤ θ ≤ hi`
/// from `theta0`. An error of `f` at the start is returned; later ones shorten
/// the step.
pub fn minimize_bounded<E>(
    mut f: impl FnMut(&[f64]) -> Result<(f64, Vec<f64>), E>,
    theta0: &[f64],
    lo: &[f64],
    hi: &[f64],
    settings: &LbfgsSettings,
) -> Result<Minimum, E> {
    let bx = Box_ { lo, hi };
    let eval_u = |u: &[f64]| -> Result<(f64, Vec<f64>), E> {
        let theta = bx.to_theta(u);
        let (v, g) = f(&theta)?;
        let jac = bx.jacobian(&theta);
        Ok((v, g.iter().zip(&jac).map(|(g, j)| g * j).collect()))
    };
    let m = minimize(eval_u, &bx.to_u(theta0), settings, &mut |_, _| {})?;
    Ok(Minimum {
        x: bx.to_theta(&m.x),
        ..m
    })
}

/// Unconstrained L-BFGS from `x0`; `on_iter(iteration, f)` after each accepted
/// step. An error of `f` at the start is returned; later ones shorten the step.
pub fn minimize<E>(
    mut f: impl FnMut(&[f64]) -> Result<(f64, Vec<f64>), E>,
    x0: &[f64],
    settings: &LbfgsSettings,
    on_iter: &mut dyn FnMut(usize, f64),
) -> Result<Minimum, E> {
    let mut evals = 0;
    let mut eval_u = |u: &[f64], evals: &mut usize| -> Result<(f64, Vec<f64>), E> {
        *evals += 1;
        f(u)
    };
    let mut u = x0.to_vec();
    let (mut fx, mut g) = eval_u(&u, &mut evals)?;
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut iters = 0;
    let mut stop = Stop::MaxIters;
    while iters < settings.max_iters {
        if g.iter().all(|v| v.abs() < settings.grad_tol) {
            stop = Stop::Gradient;
            break;
        }
        iters += 1;
        let d = two_loop(&g, &s_hist, &y_hist);
        let slope = dot(&g, &d);
        let (d, slope) = if slope < 0.0 {
            (d, slope)
        } else {
            // Not a descent direction (bad curvature pairs): restart from steepest descent.
            s_hist.clear();
            y_hist.clear();
            let d: Vec<f64> = g.iter().map(|v| -v).collect();
            let slope = dot(&g, &d);
            (d, slope)
        };
        let mut step = if s_hist.is_empty() {
            (1.0 / d.iter().map(|v| v.abs()).fold(0.0, f64::max)).min(1.0)
        } else {
            1.0
        };
        let mut accepted = None;
        for _ in 0..40 {
            let trial: Vec<f64> = u.iter().zip(&d).map(|(u, d)| u + step * d).collect();
            if let Ok((ft, gt)) = eval_u(&trial, &mut evals)
                && ft.is_finite()
                && ft <= fx + 1e-4 * step * slope
            {
                accepted = Some((trial, ft, gt));
                break;
            }
            step *= 0.5;
        }
        let Some((un, fn_, gn)) = accepted else {
            stop = Stop::NoProgress;
            break;
        };
        let s: Vec<f64> = un.iter().zip(&u).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let improvement = fx - fn_;
        if dot(&s, &y) > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() {
            s_hist.push(s);
            y_hist.push(y);
            if s_hist.len() > settings.memory {
                s_hist.remove(0);
                y_hist.remove(0);
            }
        }
        u = un;
        fx = fn_;
        g = gn;
        on_iter(iters, fx);
        if improvement < settings.f_tol * fx.abs().max(1.0) {
            stop = Stop::Tolerance;
            break;
        }
    }
    Ok(Minimum {
        x: u,
        f: fx,
        iters,
        evals,
        stop,
    })
}

/// The L-BFGS direction `−H g` from the stored pairs.
fn two_loop(g: &[f64], s_hist: &[Vec<f64>], y_hist: &[Vec<f64>]) -> Vec<f64> {
    let mut q = g.to_vec();
    let mut alpha = vec![0.0; s_hist.len()];
    for k in (0..s_hist.len()).rev() {
        let rho = 1.0 / dot(&y_hist[k], &s_hist[k]);
        alpha[k] = rho * dot(&s_hist[k], &q);
        for (qi, yi) in q.iter_mut().zip(&y_hist[k]) {
            *qi -= alpha[k] * yi;
        }
    }
    if let (Some(s), Some(y)) = (s_hist.last(), y_hist.last()) {
        let gamma = dot(s, y) / dot(y, y);
        q.iter_mut().for_each(|v| *v *= gamma);
    }
    for k in 0..s_hist.len() {
        let rho = 1.0 / dot(&y_hist[k], &s_hist[k]);
        let beta = rho * dot(&y_hist[k], &q);
        for (qi, si) in q.iter_mut().zip(&s_hist[k]) {
            *qi += (alpha[k] - beta) * si;
        }
    }
    q.iter_mut().for_each(|v| *v = -*v);
    q
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Rosenbrock function and its gradient (minimum 0 at (1, 1)).
    pub fn rosenbrock(x: &[f64]) -> Result<(f64, Vec<f64>), ()> {
        let (a, b) = (x[0], x[1]);
        let v = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
        let g = vec![
            -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
            200.0 * (b - a * a),
        ];
        Ok((v, g))
    }

    /// `f(x) = x`, defined only at x = 3: every step away from it fails.
    pub fn only_at_3(x: &[f64]) -> Result<(f64, Vec<f64>), ()> {
        if x[0] == 3.0 {
            Ok((x[0], vec![1.0]))
        } else {
            Err(())
        }
    }

    #[test]
    fn minimises_rosenbrock_inside_bounds() {
        let f = rosenbrock;
        let settings = LbfgsSettings {
            max_iters: 500,
            ..Default::default()
        };
        let m = minimize_bounded(f, &[-1.2, 1.0], &[-5.0, -5.0], &[5.0, 5.0], &settings).unwrap();
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{:?}",
            m
        );
        assert!(matches!(m.stop, Stop::Gradient | Stop::Tolerance), "{m:?}");
    }

    #[test]
    fn says_why_it_stopped() {
        let run = |max_iters, f_tol| {
            let settings = LbfgsSettings {
                max_iters,
                f_tol,
                ..Default::default()
            };
            minimize(rosenbrock, &[-1.2, 1.0], &settings, &mut |_, _| {}).unwrap()
        };
        assert_eq!(run(3, 1e-10).stop, Stop::MaxIters);
        // An improvement below 10 % of |f| ends the run early, far from the minimum.
        let m = run(500, 0.1);
        assert_eq!((m.stop, m.iters < 500), (Stop::Tolerance, true), "{m:?}");
        // A quadratic's minimum is reached: the gradient vanishes.
        let quad =
            |x: &[f64]| -> Result<(f64, Vec<f64>), ()> { Ok((x[0] * x[0], vec![2.0 * x[0]])) };
        let m = minimize(quad, &[3.0], &LbfgsSettings::default(), &mut |_, _| {}).unwrap();
        assert_eq!(m.stop, Stop::Gradient, "{m:?}");
        // Every step fails to evaluate: the start is kept and reported as no progress.
        let m = minimize(only_at_3, &[3.0], &LbfgsSettings::default(), &mut |_, _| {}).unwrap();
        assert_eq!((m.stop, m.x[0]), (Stop::NoProgress, 3.0), "{m:?}");
    }

    #[test]
    fn an_active_bound_holds() {
        // Minimum of (x − 3)² inside [−1, 2] is the bound 2.
        let f = |x: &[f64]| -> Result<(f64, Vec<f64>), ()> {
            Ok(((x[0] - 3.0).powi(2), vec![2.0 * (x[0] - 3.0)]))
        };
        let m = minimize_bounded(f, &[0.0], &[-1.0], &[2.0], &LbfgsSettings::default()).unwrap();
        assert!(m.x[0] <= 2.0 && m.x[0] > 1.99, "{:?}", m);
    }
}
