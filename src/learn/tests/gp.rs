//! Kernels, likelihood, GP prediction and the jittered Cholesky.

use faer::Mat;

use super::{fd_gradient, max_rel_err, random_points};
use crate::learn::linalg::cholesky;
use crate::learn::optim::LbfgsSettings;
use crate::learn::{
    Gp, GpSettings, HyperSettings, LearnError, LengthScales, Points, SeKernel, Standardiser,
    log_marginal,
};

fn ard_kernel() -> SeKernel {
    SeKernel {
        log_ell: vec![0.3, -0.2, 0.5],
        log_sf2: 0.4,
        log_sn2: -3.0,
    }
}

fn symmetric(n: usize, seed: u64) -> Mat<f64> {
    let r = random_points(n, n, seed);
    Mat::from_fn(n, n, |i, j| r.row(i)[j] + r.row(j)[i])
}

#[test]
fn kernel_gradient_contractions_match_finite_differences() {
    let x = random_points(12, 3, 1);
    let w = symmetric(12, 2);
    for kernel in [
        ard_kernel(),
        SeKernel::new(LengthScales::Iso, 3, 0.8, 1.3, 0.05),
    ] {
        let f = |theta: &[f64]| {
            let k = kernel.with_params(theta).matrix(&x);
            (0..12)
                .flat_map(|i| (0..12).map(move |j| (i, j)))
                .map(|(i, j)| w[(i, j)] * k[(i, j)])
                .sum::<f64>()
        };
        let analytic = kernel.grad_traces(&x, w.as_ref());
        let numeric = fd_gradient(f, &kernel.params(), 1e-5);
        let err = max_rel_err(&analytic, &numeric, 1e-3);
        assert!(err < 1e-5, "rel err {err}: {analytic:?} vs {numeric:?}");
    }
}

#[test]
fn likelihood_gradient_matches_finite_differences() {
    let x = random_points(25, 3, 3);
    let y = random_points(25, 2, 4);
    for kernel in [
        ard_kernel(),
        SeKernel::new(LengthScales::Iso, 3, 0.7, 0.9, 0.1),
    ] {
        let (_, analytic) = log_marginal(&kernel, &x, &y).unwrap();
        let f = |theta: &[f64]| log_marginal(&kernel.with_params(theta), &x, &y).unwrap().0;
        let numeric = fd_gradient(f, &kernel.params(), 1e-5);
        let err = max_rel_err(&analytic, &numeric, 1e-3);
        assert!(err < 1e-5, "rel err {err}: {analytic:?} vs {numeric:?}");
    }
}

#[test]
fn likelihood_equals_the_gaussian_density() {
    // One point: y ~ N(0, σf² + σn²).
    let kernel = SeKernel::new(LengthScales::Iso, 1, 1.0, 2.0, 0.5);
    let x = Points::new(1, 1, vec![0.3]);
    let y = Points::new(1, 1, vec![1.1]);
    let v: f64 = 2.5;
    let expected =
        -0.5 * 1.1f64.powi(2) / v - 0.5 * v.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
    let (got, _) = log_marginal(&kernel, &x, &y).unwrap();
    assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
}

fn identity_standardiser(d: usize) -> Standardiser {
    Standardiser {
        mean: vec![0.0; d],
        scale: vec![1.0; d],
    }
}

#[test]
fn prediction_equals_the_closed_form_on_two_points() {
    let (sf2, sn2, ell): (f64, f64, f64) = (1.5, 0.1, 0.7);
    let kernel = SeKernel::new(LengthScales::Iso, 1, ell, sf2, sn2);
    let x = Points::new(2, 1, vec![0.0, 1.0]);
    let y = Points::new(2, 1, vec![1.0, -0.5]);
    let gp = Gp::with_kernels(
        identity_standardiser(1),
        identity_standardiser(1),
        &x,
        &y,
        &[vec![0]],
        vec![kernel],
        2,
    )
    .unwrap();
    let k = |a: f64, b: f64| sf2 * (-0.5 * (a - b).powi(2) / (ell * ell)).exp();
    let (a, c) = (sf2 + sn2, k(0.0, 1.0));
    let det = a * a - c * c;
    let inv = [[a / det, -c / det], [-c / det, a / det]];
    let xs = 0.4;
    let ks = [k(xs, 0.0), k(xs, 1.0)];
    let alpha = [
        inv[0][0] * 1.0 + inv[0][1] * -0.5,
        inv[1][0] * 1.0 + inv[1][1] * -0.5,
    ];
    let mean = ks[0] * alpha[0] + ks[1] * alpha[1];
    let quad: f64 = (0..2)
        .map(|i| (0..2).map(|j| ks[i] * inv[i][j] * ks[j]).sum::<f64>())
        .sum();
    let var = sf2 - quad + sn2;
    let p = gp.predict(&[xs]).unwrap();
    assert!((p.mean[0] - mean).abs() < 1e-10, "{} vs {mean}", p.mean[0]);
    assert!(
        (p.sigma[0] - var.sqrt()).abs() < 1e-6,
        "{} vs {}",
        p.sigma[0],
        var.sqrt()
    );
}

#[test]
fn neighbourhood_variance_is_exact_with_all_points_and_an_upper_bound_with_fewer() {
    let x = random_points(120, 2, 5);
    let y = Points::new(
        120,
        1,
        x.rows().map(|r| (3.0 * r[0]).sin() + r[1] * r[1]).collect(),
    );
    let kernel = SeKernel::new(LengthScales::Ard, 2, 0.5, 1.0, 1e-3);
    let exact_k = kernel.matrix(&x);
    let (l, _) = cholesky(exact_k.as_ref(), "test").unwrap();
    let build = |m: usize| {
        Gp::with_kernels(
            identity_standardiser(2),
            identity_standardiser(1),
            &x,
            &y,
            &[vec![0]],
            vec![kernel.clone()],
            m,
        )
        .unwrap()
    };
    let (full, part) = (build(120), build(30));
    for q in [[0.1, -0.3], [0.9, 0.9], [-0.5, 0.2]] {
        let ks: Mat<f64> = Mat::from_fn(120, 1, |i, _| {
            kernel.se_scaled(&kernel.scale_one(x.row(i)), &kernel.scale_one(&q))
        });
        let v: Mat<f64> = faer::linalg::solvers::Solve::solve(&l, &ks);
        let quad: f64 = (0..120).map(|i| ks[(i, 0)] * v[(i, 0)]).sum();
        let exact = (kernel.sf2() - quad + kernel.sn2()).sqrt();
        let got = full.predict(&q).unwrap().sigma[0];
        assert!(
            (got - exact).abs() < 1e-4 * exact.max(1e-2),
            "{got} vs {exact}"
        );
        let approx = part.predict(&q).unwrap().sigma[0];
        // Conditioning on the 30 nearest of 120 points: never more confident
        // than the exact posterior, and close to it.
        assert!(
            approx >= exact * (1.0 - 1e-9) && approx <= 1.2 * exact,
            "{approx} vs exact {exact}"
        );
    }
}

#[test]
fn a_fitted_gp_recovers_a_smooth_function() {
    let x = random_points(300, 2, 6);
    let f = |r: &[f64]| [20.0 * (2.0 * r[0]).sin() + 5.0 * r[1], 10.0 * r[0] * r[1]];
    let y = Points::new(300, 2, x.rows().flat_map(f).collect());
    for shared in [true, false] {
        let settings = GpSettings {
            hyper: HyperSettings {
                kind: LengthScales::Ard,
                subset: 150,
                restarts: 2,
                lbfgs: LbfgsSettings::default(),
            },
            shared,
            variance_neighbors: 100,
            seed: 7,
        };
        let (gp, report) = Gp::fit(&x, &y, &settings).unwrap();
        assert_eq!(report.log_likelihoods.len(), if shared { 1 } else { 2 });
        let test = random_points(50, 2, 8);
        let mut worst: f64 = 0.0;
        for r in test.rows() {
            let p = gp.predict(r).unwrap();
            let truth = f(r);
            for ((m, s), t) in p.mean.iter().zip(&p.sigma).zip(truth) {
                worst = worst.max((m - t).abs());
                assert!(s.is_finite() && *s > 0.0);
            }
        }
        assert!(worst < 0.5, "shared={shared}: worst error {worst}");
    }
}

#[test]
fn cholesky_adds_jitter_to_a_singular_matrix_and_refuses_an_indefinite_one() {
    let singular = Mat::from_fn(3, 3, |_, _| 1.0);
    let (_, jitter) = cholesky(singular.as_ref(), "test").unwrap();
    assert!(jitter > 0.0);
    let indefinite = Mat::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.0 });
    assert!(matches!(
        cholesky(indefinite.as_ref(), "test"),
        Err(LearnError::NotPositiveDefinite { .. })
    ));
}

#[test]
fn wrong_input_dimension_is_an_error() {
    let x = random_points(10, 2, 9);
    let y = Points::new(10, 1, x.rows().map(|r| r[0]).collect());
    let gp = Gp::with_kernels(
        Standardiser::fit(&x),
        Standardiser::fit(&y),
        &x,
        &y,
        &[vec![0]],
        vec![SeKernel::new(LengthScales::Iso, 2, 1.0, 1.0, 0.1)],
        5,
    )
    .unwrap();
    assert!(matches!(
        gp.predict(&[1.0]),
        Err(LearnError::Dimension {
            expected: 2,
            got: 1,
            ..
        })
    ));
}
