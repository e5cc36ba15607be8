//! The shared GPLVM: analytic gradients of the two-view objective (back
//! constraint, free angle-private latents, inducing inputs of both views,
//! both kernels) against central differences, exact and sparse; angles
//! predicted on a toy problem far better than the training mean, from
//! either start; the model file.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::gplvm::theta;
use super::model::{assert_model_round_trip, small_model_with};
use super::{assert_gradient, random_points};
use crate::learn::gplvm::Targets;
use crate::learn::gplvm::backconstraint::BcGram;
use crate::learn::gplvm::shared::{Sgplvm, SgplvmInit, SgplvmSettings};
use crate::learn::gplvm::shared_objective::{Layout, SharedProblem};
use crate::learn::{AnyMethod, Method, Optimizer, Pca, Points};

#[test]
fn shared_gradient_matches_finite_differences() {
    let n = 14;
    let y = random_points(n, 8, 21);
    let image = Targets::new(&y, 5);
    let angles = Targets::new(&random_points(n, 3, 22), 3);
    let bc = BcGram::new(&y, 4, 2.0).unwrap();
    let layout = Layout {
        shared: 2,
        private_image: 1,
        private_angles: 1,
    };
    for m in [0, 4] {
        let problem = SharedProblem {
            views: [&image, &angles],
            layout,
            n,
            m,
            bc: &bc,
            jitter: [1e-6, 1e-6],
        };
        // A (N × 3), B (4 × 3), free latents (N × 1), Z per view (M × 3 each).
        let blocks = n * 3 + 4 * 3 + n + 2 * m * 3;
        let mut p = random_points(blocks, 1, 23 + m as u64).as_slice().to_vec();
        p.extend(theta(3));
        p.extend(theta(3));
        assert_gradient(|p| problem.eval(p).unwrap(), &p);
    }
}

fn settings(exact_max: usize) -> SgplvmSettings {
    SgplvmSettings {
        shared: 2,
        private_image: 1,
        private_angles: 1,
        image_dims: 10,
        init: SgplvmInit::Pca,
        optimizer: Optimizer::Scg,
        max_iters: 150,
        f_tol: 1e-8,
        exact_max,
        inducing: 40,
        bc_dims: 12,
        bc_width: 3.0,
        bc_ridge: 1e-3,
    }
}

/// Two joint angles (degrees) and smooth images of them in 20-d basis
/// coordinates (PCA of the rendered features, so ordered by variance).
fn toy(n: usize, seed: u64) -> (Points, Points) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let w: Vec<f64> = (0..20 * 5).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut feats = Vec::with_capacity(n * 20);
    let mut angles = Vec::with_capacity(n * 2);
    for _ in 0..n {
        let (a, b): (f64, f64) = (rng.random_range(-40.0..40.0), rng.random_range(0.0..60.0));
        let (u, v) = (a.to_radians(), b.to_radians());
        let phi = [u.sin(), u.cos(), v.sin(), (u + v).cos(), u * v];
        for c in 0..20 {
            let clean: f64 = (0..5).map(|k| w[c * 5 + k] * phi[k]).sum();
            feats.push(clean + 0.01 * rng.random_range(-1.0..1.0));
        }
        angles.extend([a, b]);
    }
    (Points::new(n, 20, feats), Points::new(n, 2, angles))
}

#[test]
fn shared_gplvm_predicts_toy_angles_better_than_the_mean() {
    let (feats, angles) = toy(160, 31);
    let train: Vec<usize> = (0..120).collect();
    let test: Vec<usize> = (120..160).collect();
    let pca = Pca::fit_exact(&feats.select(&train), 20).unwrap();
    let y = pca.project_all(&feats).unwrap();
    let (ytr, atr) = (y.select(&train), angles.select(&train));
    let mean: Vec<f64> = (0..2)
        .map(|c| atr.column(c).iter().sum::<f64>() / atr.len() as f64)
        .collect();
    // Exact objective (120 ≤ exact_max), then the sparse bound (40 inducing points).
    for exact_max in [1000, 50] {
        let mut s = Sgplvm::new(settings(exact_max), 5);
        s.fit(&ytr, &atr).unwrap();
        assert!(s.objective.1 < s.objective.0, "{:?}", s.objective);
        let (mut err, mut base) = (0.0, 0.0);
        for &i in &test {
            let p = s.predict(y.row(i)).unwrap();
            assert!(p.sigma.iter().all(|v| v.is_finite() && *v > 0.0), "{p:?}");
            for ((p, m), t) in p.mean.iter().zip(&mean).zip(angles.row(i)) {
                err += (p - t).abs();
                base += (m - t).abs();
            }
        }
        assert!(
            err < 0.1 * base,
            "exact_max {exact_max}: error {err:.1} vs the training mean's {base:.1}"
        );
        assert_eq!(s.training_latent().unwrap().dim(), 4);
    }
}

#[test]
fn a_shared_gplvm_model_round_trips_with_either_start() {
    for init in [SgplvmInit::Pca, SgplvmInit::Cca] {
        let s = Sgplvm::new(
            SgplvmSettings {
                image_dims: 6,
                bc_dims: 6,
                max_iters: 30,
                init,
                ..settings(1000)
            },
            1,
        );
        let model = small_model_with(AnyMethod::Shared(s));
        assert_eq!(model.pipeline.name(), "sgplvm");
        assert_model_round_trip(&model);
    }
}

#[test]
fn a_cca_started_shared_gplvm_predicts_toy_angles_better_than_the_mean() {
    let (feats, angles) = toy(160, 33);
    let pca = Pca::fit_exact(&feats, 20).unwrap();
    let y = pca.project_all(&feats).unwrap();
    let train: Vec<usize> = (0..120).collect();
    // Two angles: CCA has two pairs and NCCA nothing left for the angle view.
    let mut s = Sgplvm::new(
        SgplvmSettings {
            init: SgplvmInit::Cca,
            private_angles: 0,
            ..settings(1000)
        },
        5,
    );
    s.fit(&y.select(&train), &angles.select(&train)).unwrap();
    assert!(s.objective.1 < s.objective.0, "{:?}", s.objective);
    let (mut err, mut base) = (0.0, 0.0);
    let atr = angles.select(&train);
    for i in 120..160 {
        let p = s.predict(y.row(i)).unwrap();
        for (c, (p, t)) in p.mean.iter().zip(angles.row(i)).enumerate() {
            let mean = atr.column(c).iter().sum::<f64>() / 120.0;
            err += (p - t).abs();
            base += (mean - t).abs();
        }
    }
    assert!(
        err < 0.1 * base,
        "error {err:.1} vs the training mean's {base:.1}"
    );
    let mut s = Sgplvm::new(
        SgplvmSettings {
            init: SgplvmInit::Cca,
            ..settings(1000)
        },
        5,
    );
    let msg = s.fit(&y.select(&train), &atr).unwrap_err().to_string();
    assert!(msg.contains("learn.sgplvm.private_angles"), "{msg}");
}
