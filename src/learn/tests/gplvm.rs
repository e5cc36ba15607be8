//! The GPLVM: analytic gradients of the exact and sparse objectives (latent
//! points, inducing inputs, every hyperparameter, back-constraint weights)
//! against central differences; the sparse bound against the exact
//! likelihood; SCG against L-BFGS; recovery of a 1-D curve; the model file.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::model::assert_round_trip;
use super::{assert_gradient, random_points};
use crate::learn::gplvm::backconstraint::BcGram;
use crate::learn::gplvm::{Gplvm, GplvmSettings, Optimizer, Problem, Targets};
use crate::learn::{
    AnyReducer, LbfgsSettings, Lle, PcaReducer, Points, Reducer, ScgSettings, minimize, scg,
};

pub fn theta(q: usize) -> Vec<f64> {
    let mut t: Vec<f64> = (0..q).map(|c| 0.2 - 0.3 * c as f64).collect();
    t.extend([0.3, -1.5, -2.0]);
    t
}

fn check_gradient(problem: &Problem<'_>, p: &[f64]) {
    assert_gradient(|p| problem.eval(p).unwrap(), p);
}

fn params(x: &Points, z: Option<&Points>, q: usize) -> Vec<f64> {
    let mut p = x.as_slice().to_vec();
    if let Some(z) = z {
        p.extend_from_slice(z.as_slice());
    }
    p.extend(theta(q));
    p
}

#[test]
fn exact_gradient_matches_finite_differences() {
    let (n, q) = (12, 2);
    let t = Targets::new(&random_points(n, 5, 1), 5);
    let x = random_points(n, q, 2);
    let problem = Problem {
        targets: &t,
        n,
        q,
        m: 0,
        bc: None,
        jitter: 0.0,
    };
    check_gradient(&problem, &params(&x, None, q));
}

#[test]
fn sparse_gradient_matches_finite_differences() {
    let (n, m, q) = (15, 5, 2);
    // A rank-3 factor of 6-column targets: D = 6 stays in the log-determinant.
    let t = Targets::new(&random_points(n, 6, 3), 3);
    assert_eq!((t.d, t.factor.ncols()), (6, 3));
    let x = random_points(n, q, 4);
    let z = random_points(m, q, 5);
    let problem = Problem {
        targets: &t,
        n,
        q,
        m,
        bc: None,
        jitter: 1e-6,
    };
    check_gradient(&problem, &params(&x, Some(&z), q));
}

#[test]
fn back_constrained_gradients_match_finite_differences() {
    let (n, q) = (14, 2);
    let y = random_points(n, 6, 6);
    let t = Targets::new(&y, 6);
    let bc = BcGram::new(&y, 4, 2.0).unwrap();
    // A (N × Q) then B (bc_dims × Q), as one block of latent parameters.
    let a = random_points(n + 4, q, 7);
    let z = random_points(4, q, 8);
    for (m, z) in [(0, None), (4, Some(&z))] {
        let problem = Problem {
            targets: &t,
            n,
            q,
            m,
            bc: Some(&bc),
            jitter: 1e-6,
        };
        check_gradient(&problem, &params(&a, z, q));
    }
}

#[test]
fn sparse_bound_approaches_the_exact_likelihood() {
    let (n, q) = (16, 2);
    let t = Targets::new(&random_points(n, 5, 9), 5);
    let x = random_points(n, q, 10);
    let exact = Problem {
        targets: &t,
        n,
        q,
        m: 0,
        bc: None,
        jitter: 0.0,
    };
    let f_exact = exact.eval(&params(&x, None, q)).unwrap().0;
    // Nested inducing sets: the bound can only tighten, and meets the exact
    // objective when the inducing inputs are the latent points themselves.
    let mut last = f64::INFINITY;
    for m in [2, 4, 8, 16] {
        let idx: Vec<usize> = (0..m).collect();
        let z = x.select(&idx);
        let sparse = Problem {
            targets: &t,
            n,
            q,
            m,
            bc: None,
            jitter: 1e-10,
        };
        let f = sparse.eval(&params(&x, Some(&z), q)).unwrap().0;
        assert!(
            f >= f_exact - 1e-6,
            "M = {m}: bound {f} below exact {f_exact}"
        );
        assert!(f <= last + 1e-9, "M = {m}: bound {f} looser than {last}");
        last = f;
    }
    assert!(
        (last - f_exact).abs() < 1e-6 * f_exact.abs(),
        "M = N: {last} vs exact {f_exact}"
    );
}

/// Points on a smooth curve `t ↦ W φ(t)` in `d` dimensions with small noise, and their t.
fn curve(n: usize, d: usize, seed: u64) -> (Points, Vec<f64>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let w: Vec<[f64; 3]> = (0..d)
        .map(|_| {
            [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ]
        })
        .collect();
    let ts: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let data = ts
        .iter()
        .flat_map(|&t| {
            let phi = [t, (3.0 * t).sin(), (2.0 * t).cos()];
            w.iter()
                .map(|w| w[0] * phi[0] + w[1] * phi[1] + w[2] * phi[2])
                .collect::<Vec<_>>()
        })
        .map(|v| v + 0.01 * rng.random_range(-1.0..1.0))
        .collect();
    (Points::new(n, d, data), ts)
}

/// Points `W [u, v, sin 2u, cos 2v, uv]` + uniform noise of half-width `noise`, (u, v) uniform in [0, 1]².
fn sheet(n: usize, d: usize, noise: f64, seed: u64) -> Points {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let w: Vec<f64> = (0..d * 5).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut data = Vec::with_capacity(n * d);
    for _ in 0..n {
        let (u, v): (f64, f64) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        let phi = [u, v, (2.0 * u).sin(), (2.0 * v).cos(), u * v];
        for c in 0..d {
            let clean: f64 = (0..5).map(|k| w[c * 5 + k] * phi[k]).sum();
            data.push(clean + noise * rng.random_range(-1.0..1.0));
        }
    }
    Points::new(n, d, data)
}

#[test]
fn scg_and_lbfgs_reach_the_same_objective() {
    // N = 100, D = 20, Q = 2, exact objective, from the standardised PCA
    // start: a noisy smooth 2-D sheet, so both latent dimensions are used and
    // the optimum is well conditioned.
    let (n, q) = (100, 2);
    let y = sheet(n, 20, 0.1, 11);
    let t = Targets::new(&y, 20);
    let mut pca = PcaReducer::new(q);
    let x0 = pca.fit(&y).unwrap();
    let x0 = crate::learn::Standardiser::fit(&x0).apply_all(&x0);
    let problem = Problem {
        targets: &t,
        n,
        q,
        m: 0,
        bc: None,
        jitter: 0.0,
    };
    let mut p0 = x0.as_slice().to_vec();
    p0.extend(crate::learn::gplvm::initial_kernel(q, &t, n).params());
    let f = |p: &[f64]| problem.eval(p);
    let a = scg(
        f,
        &p0,
        &ScgSettings {
            max_iters: 4000,
            x_tol: 1e-6,
            f_tol: 1e-10,
        },
        &mut |_, _| {},
    )
    .unwrap();
    let b = minimize(
        f,
        &p0,
        &LbfgsSettings {
            max_iters: 4000,
            memory: 20,
            grad_tol: 1e-6,
            f_tol: 1e-11,
        },
        &mut |_, _| {},
    )
    .unwrap();
    let f0 = problem.eval(&p0).unwrap().0;
    assert!(a.f < f0 - 1.0, "SCG did not improve: {} → {}", f0, a.f);
    let rel = (a.f - b.f).abs() / a.f.abs().max(b.f.abs());
    assert!(
        rel < 1e-4,
        "SCG {} vs L-BFGS {} (relative {rel:e})",
        a.f,
        b.f
    );
}

fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let rank = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
        let mut r = vec![0.0; v.len()];
        for (k, &i) in idx.iter().enumerate() {
            r[i] = k as f64;
        }
        r
    };
    super::abs_corr(&rank(a), &rank(b))
}

fn settings(dims: usize) -> GplvmSettings {
    GplvmSettings {
        dims,
        rank: 50,
        optimizer: Optimizer::Scg,
        max_iters: 200,
        f_tol: 1e-8,
        exact_max: 1000,
        inducing: 20,
        bc_dims: 50,
        bc_width: 3.0,
        bc_ridge: 1e-3,
        refine_iters: 0,
        refine_dims: 0,
        refine_neighbors: 0,
    }
}

#[test]
fn a_curve_in_50_d_is_recovered() {
    let (y, ts) = curve(80, 50, 12);
    for exact_max in [1000, 10] {
        let mut g = Gplvm::new(
            GplvmSettings {
                exact_max,
                ..settings(1)
            },
            AnyReducer::Lle(Lle::new(1, 8, 1e-3)),
            1,
        );
        let x = g.fit(&y).unwrap();
        assert!(g.objective.1 < g.objective.0, "{:?}", g.objective);
        let rho = spearman(&x.column(0), &ts);
        assert!(rho > 0.99, "exact_max {exact_max}: |Spearman| {rho}");
        // The out-of-sample mapping of a training input is its latent point.
        for i in [0, 40, 79] {
            let xi = g.transform(y.row(i)).unwrap();
            assert!((xi[0] - x.row(i)[0]).abs() < 1e-9);
        }
    }
}

#[test]
fn a_gplvm_model_round_trips() {
    let g = Gplvm::new(
        GplvmSettings {
            rank: 6,
            bc_dims: 6,
            max_iters: 30,
            ..settings(2)
        },
        AnyReducer::Pca(PcaReducer::new(2)),
        1,
    );
    assert_round_trip(AnyReducer::Gplvm(Box::new(g)));
}

#[test]
fn a_refined_gplvm_model_round_trips() {
    let g = Gplvm::new(
        GplvmSettings {
            rank: 6,
            bc_dims: 6,
            max_iters: 30,
            refine_iters: 5,
            refine_dims: 4,
            refine_neighbors: 10,
            ..settings(2)
        },
        AnyReducer::Pca(PcaReducer::new(2)),
        1,
    );
    assert_round_trip(AnyReducer::Gplvm(Box::new(g)));
}

/// A GPLVM of the 2-D sheet with refinement (`exact_max` picks the exact
/// objective or the sparse bound for the fit).
fn refined(exact_max: usize, refine_dims: usize) -> (Gplvm, Points) {
    let y = sheet(60, 12, 0.2, 21);
    let mut g = Gplvm::new(
        GplvmSettings {
            rank: 12,
            bc_dims: 12,
            max_iters: 60,
            exact_max,
            inducing: 15,
            refine_iters: 20,
            refine_dims,
            refine_neighbors: 25,
            ..settings(2)
        },
        AnyReducer::Pca(PcaReducer::new(2)),
        3,
    );
    g.fit(&y).unwrap();
    (g, y)
}

#[test]
fn refinement_gradient_matches_finite_differences() {
    for (exact_max, k) in [(1000, 12), (10, 5)] {
        let (g, _) = refined(exact_max, k);
        let rf = g.refinement.as_ref().unwrap();
        assert_eq!(rf.dims(), k);
        let y_new = sheet(3, 12, 0.2, 22);
        for (i, x) in [[0.3, -0.2], [1.5, 0.8], [-2.0, 2.5]].iter().enumerate() {
            let p = rf.local_posterior(x).unwrap();
            assert_eq!(p.inputs.len(), 25);
            // Near the data σ²(x) is σw² plus a difference of nearly equal
            // terms: the value is only good to ~1e-12 there, hence h = 1e-4.
            let (_, g) = rf.objective(&p, y_new.row(i), x);
            let fd = super::fd_gradient(|x| rf.objective(&p, y_new.row(i), x).0, x, 1e-4);
            let scale = fd.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let err = super::max_rel_err(&g, &fd, 1e-3 * scale);
            assert!(err < 1e-5, "case {i}: relative gradient error {err:e}");
        }
    }
}

#[test]
fn refinement_lowers_the_point_objective() {
    let (g, y) = refined(10, 12);
    let rf = g.refinement.as_ref().unwrap();
    assert_eq!(g.inputs_used(), Some(12));
    let y_new = sheet(10, 12, 0.2, 23);
    let mut moved = 0;
    for row in y_new.rows().chain(y.rows().take(5)) {
        let x0 = g.mapping.map(row).unwrap();
        let x = g.transform(row).unwrap();
        let p = rf.local_posterior(&x0).unwrap();
        let (f0, f1) = (rf.objective(&p, row, &x0).0, rf.objective(&p, row, &x).0);
        assert!(f1 <= f0, "{f1} > {f0}");
        moved += usize::from(f1 < f0 - 1e-6);
    }
    assert!(moved > 0, "the refinement never moved a point");
    assert!(g.transform(&y.row(0)[..11]).is_err());
}
