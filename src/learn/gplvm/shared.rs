//! The shared GPLVM (Ek et al.; the report's Approach 1) as a [`Method`]: one
//! latent space generating both the image features (the leading
//! `image_dims` basis coordinates, i.e. PCA-`image_dims` of the features)
//! and the standardised joint angles, with optional private dimensions per
//! view ([`shared_objective`](super::shared_objective)). It sees the angles
//! while fitting and predicts them itself: `transform(y*)` is the image
//! back constraint (the angle-private coordinates, which no image
//! determines, are those of the training latent nearest in the shared
//! coordinates), `predict_latent(x*)` the angle view's GP posterior
//! ([`ViewPosterior`]) at x*, mean ± σ in degrees.
//!
//! Start (`init`), on the two views each scaled to unit total variance:
//! `pca`, the shared columns PCA of the two views side by side, each
//! private block PCA of its view's residual after the shared columns; or
//! `cca`, the report's CCA/NCCA start ([`cca`](super::cca)); columns
//! standardised. Sparse bound
//! (M inducing inputs per view, started at a seeded subset of the start
//! latents) above `exact_max` training points.

use faer::Mat;
use faer::linalg::solvers::Qr;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::backconstraint::{BackConstraint, BcGram};
use super::cca;
use super::kernel::ArdBias;
use super::posterior::ViewPosterior;
use super::shared_objective::{Layout, SharedProblem, hcat};
use super::{Targets, initial_kernel, optimise};
pub use crate::config::{SgplvmInit, SgplvmSettings};
use crate::learn::error::{LearnError, check_dim};
use crate::learn::gp::Prediction;
use crate::learn::method::Method;
use crate::learn::pca::Pca;
use crate::learn::points::{Points, sq_dist};
use crate::learn::standardise::Standardiser;

impl SgplvmSettings {
    pub fn layout(&self) -> Layout {
        Layout {
            shared: self.shared,
            private_image: self.private_image,
            private_angles: self.private_angles,
        }
    }
}

/// A fitted (or, before `fit`, configured) shared GPLVM.
#[derive(Debug, Clone, PartialEq)]
pub struct Sgplvm {
    pub settings: SgplvmSettings,
    /// Seed of the inducing-point choice.
    pub seed: u64,
    /// Standardisation of the angle view (degrees → unit variance).
    pub angles: Standardiser,
    /// Image features → shared and image-private latent columns.
    pub mapping: BackConstraint,
    /// Training latents (N × Q; empty before `fit`).
    pub latent: Points,
    /// The angle view's posterior.
    pub posterior: ViewPosterior,
    /// Negative log likelihood (+ prior) at the start and at the end of the fit.
    pub objective: (f64, f64),
}

/// PCA of `v` to `k` columns, refusing fewer.
pub(super) fn pca_columns(v: &Points, k: usize, what: &str) -> Result<Points, LearnError> {
    if k == 0 {
        return Ok(Points::zeros(v.len(), 0));
    }
    let pca = Pca::fit_exact(v, k)?;
    if pca.dim() < k {
        return Err(LearnError::TooFew {
            what: format!("shared GPLVM start: {what} dimensions"),
            need: k,
            got: pca.dim(),
        });
    }
    pca.project_all(v)
}

/// The PCA start (unstandardised) of the scaled views.
fn pca_start(scaled: [&Points; 2], l: Layout) -> Result<Points, LearnError> {
    let shared = pca_columns(&hcat(scaled[0], scaled[1]), l.shared, "shared")?;
    let q = Qr::new(shared.as_mat()).compute_thin_Q();
    let mut x = shared;
    for (view, k, what) in [
        (scaled[0], l.private_image, "image-private"),
        (scaled[1], l.private_angles, "angle-private"),
    ] {
        let v = view.as_mat();
        let resid: Mat<f64> = v - &q * (q.transpose() * v);
        x = hcat(
            &x,
            &pca_columns(&Points::from_mat(resid.as_ref()), k, what)?,
        );
    }
    Ok(x)
}

/// The standardised start latents for the two views' centred targets.
fn initial_latent(views: [&Targets; 2], l: Layout, init: SgplvmInit) -> Result<Points, LearnError> {
    let n = views[0].factor.nrows();
    let scaled = views.map(|t| {
        let s = (t.sq_norm / n as f64).sqrt().max(1e-300);
        Points::from_mat((&t.factor * faer::Scale(1.0 / s)).as_ref())
    });
    let scaled = [&scaled[0], &scaled[1]];
    let x = match init {
        SgplvmInit::Pca => pca_start(scaled, l)?,
        SgplvmInit::Cca => cca::start(scaled, l)?,
    };
    Ok(Standardiser::fit(&x).apply_all(&x))
}

impl Sgplvm {
    /// An unfitted shared GPLVM drawing its inducing points with `seed`.
    pub fn new(settings: SgplvmSettings, seed: u64) -> Self {
        let l = settings.layout();
        let q_angles = l.cols(1).len();
        Self {
            settings,
            seed,
            angles: Standardiser {
                mean: Vec::new(),
                scale: Vec::new(),
            },
            mapping: BackConstraint {
                inputs: Points::zeros(0, 0),
                gamma: 1.0,
                weights: Points::zeros(0, l.mapped()),
                linear: Points::zeros(0, l.mapped()),
            },
            latent: Points::zeros(0, l.q()),
            posterior: ViewPosterior {
                inputs: Points::zeros(0, q_angles),
                kernel: ArdBias::from_params(&vec![0.0; ArdBias::n_params(q_angles)]),
                weights: Points::zeros(0, 0),
                cov: Points::zeros(0, 0),
            },
            objective: (f64::NAN, f64::NAN),
        }
    }

    fn check_fitted(&self) -> Result<(), LearnError> {
        if self.latent.is_empty() {
            return Err(LearnError::Invalid(
                "the sgplvm method is used before it was fitted".into(),
            ));
        }
        Ok(())
    }
}

impl Method for Sgplvm {
    fn name(&self) -> String {
        "sgplvm".into()
    }

    fn fit(&mut self, y: &Points, angles: &Points) -> Result<(), LearnError> {
        let s = self.settings;
        let l = s.layout();
        let n = y.len();
        check_dim("sgplvm training angles (rows)", n, angles.len())?;
        if y.dim() < s.image_dims {
            return Err(LearnError::TooFew {
                what: "shared GPLVM image view (basis coordinates)".into(),
                need: s.image_dims,
                got: y.dim(),
            });
        }
        let angle_std = Standardiser::fit(angles);
        let t_image = Targets::new(&y.leading(s.image_dims), s.image_dims);
        let t_angles = Targets::new(&angle_std.apply_all(angles), angles.dim());
        let views = [&t_image, &t_angles];
        let x0 = initial_latent(views, l, s.init)?;
        let mapped: Vec<usize> = (0..l.mapped()).collect();
        let bc = BcGram::new(y, s.bc_dims, s.bc_width)?;
        let (a0, b0) = bc.fit_weights(&x0.columns(&mapped), s.bc_ridge)?;
        let m = if n > s.exact_max {
            s.inducing.min(n)
        } else {
            0
        };
        let kerns = [0, 1].map(|v| initial_kernel(l.cols(v).len(), views[v], n));
        let problem = SharedProblem {
            views,
            layout: l,
            n,
            m,
            bc: &bc,
            jitter: [0, 1].map(|v| 1e-6 * (kerns[v].sf2() + kerns[v].bias())),
        };
        let free0 = x0.columns(&l.free_cols());
        let mut p0 = a0.as_slice().to_vec();
        p0.extend_from_slice(b0.as_slice());
        p0.extend_from_slice(free0.as_slice());
        if m > 0 {
            let xs = hcat(&bc.apply(&a0, &b0), &free0);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
            let mut idx = sample(&mut rng, n, m).into_vec();
            idx.sort_unstable();
            let start = xs.select(&idx);
            for v in 0..2 {
                p0.extend_from_slice(start.columns(&l.cols(v)).as_slice());
            }
        }
        for k in &kerns {
            p0.extend(k.params());
        }
        let f0 = problem.eval(&p0)?.0;
        let p = optimise(
            "sgplvm",
            s.optimizer,
            s.max_iters,
            s.f_tol,
            |p| problem.eval(p),
            &p0,
        )?;
        let f1 = problem.eval(&p)?.0;
        let parts = problem.unpack(&p);
        let x = problem.latent(&parts);
        self.posterior = ViewPosterior::new(
            &t_angles,
            &x.columns(&l.cols(1)),
            parts.z[1].as_ref(),
            &parts.kern[1],
            problem.jitter[1],
        )?;
        self.mapping = bc.finish(parts.a, parts.b);
        self.latent = x;
        self.angles = angle_std;
        self.objective = (f0, f1);
        Ok(())
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        self.check_fitted()?;
        let mut x = self.mapping.map(y)?;
        let l = self.settings.layout();
        if l.private_angles > 0 {
            let shared = &x[..l.shared];
            let nearest = self
                .latent
                .rows()
                .map(|r| sq_dist(&r[..l.shared], shared))
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(0, |(i, _)| i);
            x.extend_from_slice(&self.latent.row(nearest)[l.mapped()..]);
        }
        Ok(x)
    }

    fn inputs_used(&self) -> Option<usize> {
        // The back constraint is all `transform` reads of the input.
        Some(self.mapping.inputs.dim())
    }

    fn predict_latent(&self, x: &[f64]) -> Result<Prediction, LearnError> {
        self.check_fitted()?;
        let l = self.settings.layout();
        check_dim("sgplvm latent point", l.q(), x.len())?;
        let xa: Vec<f64> = l.cols(1).iter().map(|&c| x[c]).collect();
        let (mean, sd) = self.posterior.predict(&xa)?;
        let s = &self.angles;
        Ok(Prediction {
            mean: mean
                .iter()
                .zip(s.mean.iter().zip(&s.scale))
                .map(|(v, (m, sc))| v * sc + m)
                .collect(),
            sigma: s.scale.iter().map(|sc| sd * sc).collect(),
        })
    }

    fn training_latent(&self) -> Option<&Points> {
        (!self.latent.is_empty()).then_some(&self.latent)
    }
}
