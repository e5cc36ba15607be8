//! PCA against an SVD, Isomap on the swiss roll, LLE on the S-curve, and
//! out-of-sample `transform` of training points for every reducer.

use faer::Mat;
use faer::prelude::SolveLstsq;

use super::{abs_corr, random_points};
use crate::learn::synthetic::{s_curve, swiss_roll};
use crate::learn::{Isomap, LearnError, Lle, Pca, PcaReducer, Points, Randomized, Reducer};

/// Best |correlation| of `target` with any linear combination of the
/// embedding's columns (least squares): "after alignment".
fn aligned_corr(emb: &Points, target: &[f64]) -> f64 {
    let n = emb.len();
    let d = emb.dim();
    let a = Mat::from_fn(n, d + 1, |i, j| if j == d { 1.0 } else { emb.row(i)[j] });
    let b = Mat::from_fn(n, 1, |i, _| target[i]);
    let coef = a.qr().solve_lstsq(&b);
    let fit: Vec<f64> = (0..n)
        .map(|i| (0..=d).map(|j| a[(i, j)] * coef[(j, 0)]).sum())
        .collect();
    abs_corr(&fit, target)
}

#[test]
fn randomized_pca_matches_the_svd() {
    // Rank-5 data in 40-D plus small noise: the top components are well separated.
    let basis = random_points(5, 40, 11);
    let coef = random_points(200, 5, 12);
    let noise = random_points(200, 40, 13);
    let data: Vec<f64> = (0..200)
        .flat_map(|i| {
            let (c, b, nz) = (&coef, &basis, &noise);
            (0..40).map(move |j| {
                (0..5)
                    .map(|k| c.row(i)[k] * (k + 1) as f64 * b.row(k)[j])
                    .sum::<f64>()
                    + 1e-3 * nz.row(i)[j]
            })
        })
        .collect();
    let y = Points::new(200, 40, data);
    let sketch = Randomized {
        oversample: 10,
        power_iters: 2,
        seed: 1,
    };
    let exact = Pca::fit_exact(&y, 5).unwrap();
    let fast = Pca::fit_randomized(&y, 5, &sketch).unwrap();
    // Reference: faer's SVD of the centred data directly.
    let mean: Vec<f64> = (0..40)
        .map(|j| y.column(j).iter().sum::<f64>() / 200.0)
        .collect();
    let c = Mat::from_fn(200, 40, |i, j| y.row(i)[j] - mean[j]);
    let svd = c.thin_svd().unwrap();
    for k in 0..5 {
        let s = svd.S().column_vector()[k];
        assert!((exact.variances[k] - s * s / 199.0).abs() < 1e-9 * s * s);
        assert!(
            (fast.variances[k] / exact.variances[k] - 1.0).abs() < 1e-6,
            "variance {k}"
        );
        let v = svd.V().col(k);
        for pca in [&exact, &fast] {
            let dot: f64 = (0..40).map(|j| pca.components.row(k)[j] * v[j]).sum();
            assert!((dot.abs() - 1.0).abs() < 1e-6, "component {k}: |dot| {dot}");
        }
    }
    // Projections reproduce the data's coordinates: orthonormal rows.
    let p = exact.project(y.row(3)).unwrap();
    let back: Vec<f64> = (0..40)
        .map(|j| {
            mean[j]
                + (0..5)
                    .map(|k| p[k] * exact.components.row(k)[j])
                    .sum::<f64>()
        })
        .collect();
    let err: f64 = back
        .iter()
        .zip(y.row(3))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-2, "reconstruction error {err}");
}

#[test]
fn isomap_recovers_the_swiss_roll() {
    let (x, t) = swiss_roll(1200, 0.0, 21);
    // The roll's intrinsic coordinates: arc length along the spiral, and height.
    let arc: Vec<f64> = t
        .column(0)
        .iter()
        .map(|&u| 0.5 * (u * (1.0 + u * u).sqrt() + u.asinh()))
        .collect();
    let emb = Isomap::new(2, 9).fit(&x).unwrap();
    for (c, truth) in [arc, t.column(1)].iter().enumerate() {
        let r = aligned_corr(&emb, truth);
        assert!(r > 0.99, "intrinsic coordinate {c}: |corr| {r}");
    }
}

#[test]
fn isomap_refuses_a_disconnected_graph_naming_k() {
    // Two far-apart clusters.
    let a = random_points(30, 3, 22);
    let data: Vec<f64> = a
        .as_slice()
        .iter()
        .copied()
        .chain(a.as_slice().iter().map(|v| v + 100.0))
        .collect();
    let y = Points::new(60, 3, data);
    let err = Isomap::new(2, 5).fit(&y).unwrap_err();
    assert!(
        matches!(
            err,
            LearnError::Disconnected {
                k: 5,
                components: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("k = 5") || err.to_string().contains("5-nearest"),
        "{err}"
    );
}

#[test]
fn lle_unrolls_the_s_curve() {
    let (x, t) = s_curve(800, 23);
    let mut lle = Lle::new(2, 12, 1e-3);
    let emb = lle.fit(&x).unwrap();
    let r = aligned_corr(&emb, &t.column(0));
    assert!(r > 0.95, "position along the curve: |corr| {r}");
}

#[test]
fn transform_of_a_training_point_returns_its_embedding() {
    let (x, _) = swiss_roll(400, 0.0, 24);
    let mut reducers: Vec<(&str, Box<dyn Reducer>, f64)> = vec![
        ("pca", Box::new(PcaReducer::new(2)), 1e-9),
        ("isomap", Box::new(Isomap::new(2, 10)), 1e-3),
        ("lle", Box::new(Lle::new(2, 10, 1e-3)), 0.05),
    ];
    for (name, r, tol) in reducers.iter_mut() {
        let emb = r.fit(&x).unwrap();
        let spread: f64 = (0..2)
            .map(|c| {
                let col = emb.column(c);
                col.iter().cloned().fold(f64::MIN, f64::max)
                    - col.iter().cloned().fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max);
        for i in [0, 57, 399] {
            let got = r.transform(x.row(i)).unwrap();
            let err = got
                .iter()
                .zip(emb.row(i))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                err <= *tol * spread,
                "{name}: point {i} maps {err} away (spread {spread})"
            );
        }
        assert!(
            r.transform(&[1.0, 2.0]).is_err(),
            "{name}: wrong input dimension accepted"
        );
    }
}
