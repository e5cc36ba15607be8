//! The Gaussian process latent variable model (Lawrence 2005) as a reducer:
//! latent points X (N × Q) and kernel hyperparameters maximise the GP
//! likelihood of the training inputs Y (basis coordinates, centred). Starts
//! from a PCA, LLE or Isomap embedding with standardised columns (as GPmat
//! and GPy initialise), a unit Gaussian prior on X, optimised by SCG or
//! L-BFGS. The exact objective ([`exact`]) below `exact_max` training points,
//! the sparse bound ([`sparse`], M inducing points) above. Back-constrained
//! ([`backconstraint`]): X is a kernel regression of Y, so the out-of-sample
//! mapping is that regression, evaluated in closed form, optionally refined
//! by the point likelihood ([`refine`]; off by default).
//!
//! Y enters through a factor `Ŷ` with `ŶŶᵀ = YYᵀ`: its leading `rank`
//! columns, which — the inputs being PCA-basis coordinates, ordered by
//! variance — is the rank-r PCA factor of the features; `D` in the
//! log-determinant stays the true number of input columns.
//!
//! The shared GPLVM ([`shared`]) fits one latent space to two views, the
//! image features and the joint angles, through the same objectives.

pub mod backconstraint;
pub mod cca;
pub mod exact;
pub mod kernel;
pub mod posterior;
pub mod refine;
pub mod shared;
pub mod shared_objective;
pub mod sparse;

pub use crate::config::{GplvmSettings, Optimizer};
use faer::Mat;
use faer::linalg::solvers::Llt;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_xoshiro::Xoshiro256PlusPlus;

use self::backconstraint::{BackConstraint, BcGram};
use self::kernel::ArdBias;
use self::refine::Refinement;
use super::error::LearnError;
use super::optim::{LbfgsSettings, minimize};
use super::points::Points;
use super::reducer::{AnyReducer, Reducer, ReducerKind};
use super::scg::{ScgSettings, scg};
use super::standardise::Standardiser;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The centred targets as a factor `Ŷ` (N × r) and the true column count D.
pub struct Targets {
    pub factor: Mat<f64>,
    pub d: usize,
    /// `‖Ŷ‖²_F`.
    pub sq_norm: f64,
}

impl Targets {
    /// Centres `y` and keeps its leading `rank` columns.
    pub fn new(y: &Points, rank: usize) -> Self {
        let s = Standardiser::fit(y);
        let r = rank.min(y.dim());
        let factor = Mat::from_fn(y.len(), r, |i, c| y.row(i)[c] - s.mean[c]);
        let sq_norm = (0..r)
            .map(|c| (0..y.len()).map(|i| factor[(i, c)].powi(2)).sum::<f64>())
            .sum();
        Self {
            factor,
            d: y.dim(),
            sq_norm,
        }
    }
}

/// Gradient of an objective with respect to X, the inducing inputs Z (sparse
/// only) and the log hyperparameters.
pub struct Grad {
    pub x: Mat<f64>,
    pub z: Option<Mat<f64>>,
    pub theta: Vec<f64>,
}

/// Cholesky that fails instead of adding jitter: inside an optimisation a
/// non-positive-definite kernel matrix means "step rejected", and a jittered
/// value would not match its gradient.
fn strict_cholesky(k: &Mat<f64>, what: &str) -> Result<Llt<f64>, LearnError> {
    k.llt(faer::Side::Lower)
        .map_err(|_| LearnError::NotPositiveDefinite {
            what: what.into(),
            jitter: 0.0,
        })
}

pub(super) fn add_mat(v: &mut Vec<f64>, m: &Mat<f64>) {
    for i in 0..m.nrows() {
        v.extend((0..m.ncols()).map(|c| m[(i, c)]));
    }
}

/// The negative log likelihood of one view's targets at latent points `x`:
/// exact without inducing inputs `z`, the sparse bound with them.
pub fn view_objective(
    t: &Targets,
    x: &Points,
    z: Option<&Points>,
    kern: &ArdBias,
    jitter: f64,
) -> Result<(f64, Grad), LearnError> {
    match z {
        None => exact::objective(t, x, kern),
        Some(z) => sparse::objective(t, x, z, kern, jitter),
    }
}

/// The unit Gaussian prior on the latent points, `½‖X‖²` (its gradient is X).
pub fn prior(x: &Points) -> f64 {
    0.5 * x.as_slice().iter().map(|v| v * v).sum::<f64>()
}

/// The whole objective over one flat parameter vector `[latent (N·Q: X, or
/// the back-constraint weights A then B), Z (M·Q, sparse), θ]`:
/// the (exact or sparse) negative log likelihood plus the prior `½‖X‖²`.
pub struct Problem<'a> {
    pub targets: &'a Targets,
    pub n: usize,
    pub q: usize,
    /// Inducing points (0: exact objective).
    pub m: usize,
    pub bc: Option<&'a BcGram>,
    pub jitter: f64,
}

impl Problem<'_> {
    /// Parameters before Z: X, or A and B.
    pub fn n_latent_params(&self) -> usize {
        (self.n + self.bc.map_or(0, BcGram::dims)) * self.q
    }

    /// Latent points X of parameters `p`.
    pub fn latent(&self, p: &[f64]) -> Points {
        let nq = self.n * self.q;
        let a = Points::new(self.n, self.q, p[..nq].to_vec());
        match self.bc {
            Some(bc) => {
                let b = Points::new(bc.dims(), self.q, p[nq..self.n_latent_params()].to_vec());
                bc.apply(&a, &b)
            }
            None => a,
        }
    }

    /// Objective value and gradient.
    pub fn eval(&self, p: &[f64]) -> Result<(f64, Vec<f64>), LearnError> {
        let nq = self.n_latent_params();
        let mq = self.m * self.q;
        let x = self.latent(p);
        let kern = ArdBias::from_params(&p[nq + mq..]);
        let z = (self.m > 0).then(|| Points::new(self.m, self.q, p[nq..nq + mq].to_vec()));
        let (mut v, g) = view_objective(self.targets, &x, z.as_ref(), &kern, self.jitter)?;
        v += prior(&x);
        let gx = Points::new(
            self.n,
            self.q,
            (0..self.n)
                .flat_map(|i| (0..self.q).map(move |c| (i, c)))
                .map(|(i, c)| g.x[(i, c)] + x.row(i)[c])
                .collect(),
        );
        let mut out = match self.bc {
            Some(bc) => {
                let (ga, gb) = bc.pull_back(&gx);
                let mut v = ga.as_slice().to_vec();
                v.extend_from_slice(gb.as_slice());
                v
            }
            None => gx.as_slice().to_vec(),
        };
        if let Some(gz) = &g.z {
            add_mat(&mut out, gz);
        }
        out.extend(g.theta);
        Ok((v, out))
    }
}

/// A fitted (or, before `fit`, configured) back-constrained GPLVM.
#[derive(Debug, Clone, PartialEq)]
pub struct Gplvm {
    pub settings: GplvmSettings,
    /// Seed of the inducing-point choice.
    pub seed: u64,
    /// The embedding it starts from (PCA, LLE or Isomap).
    pub init_kind: ReducerKind,
    /// The unfitted start reducer (present only before `fit`).
    pub init: Option<Box<AnyReducer>>,
    pub kernel: ArdBias,
    /// The out-of-sample mapping (empty before `fit`).
    pub mapping: BackConstraint,
    /// Its refinement by the point likelihood (`refine_iters` > 0).
    pub refinement: Option<Refinement>,
    /// Negative log likelihood (+ prior) at the start and at the end of the fit.
    pub objective: (f64, f64),
}

impl Gplvm {
    /// A GPLVM that starts from `init`'s embedding (of `settings.dims`
    /// dimensions), drawing its inducing points with `seed`.
    pub fn new(settings: GplvmSettings, init: AnyReducer, seed: u64) -> Self {
        Self {
            settings,
            seed,
            init_kind: init.kind(),
            init: Some(Box::new(init)),
            kernel: ArdBias::from_params(&vec![0.0; ArdBias::n_params(settings.dims)]),
            mapping: BackConstraint {
                inputs: Points::zeros(0, 0),
                gamma: 1.0,
                weights: Points::zeros(0, settings.dims),
                linear: Points::zeros(0, settings.dims),
            },
            refinement: None,
            objective: (f64::NAN, f64::NAN),
        }
    }

    /// The reducer kind: `gplvm-` + the start embedding's.
    pub fn kind(&self) -> ReducerKind {
        match self.init_kind {
            ReducerKind::Lle => ReducerKind::GplvmLle,
            ReducerKind::Isomap => ReducerKind::GplvmIsomap,
            _ => ReducerKind::GplvmPca,
        }
    }
}

/// Starting hyperparameters for standardised latents and targets `t`.
pub fn initial_kernel(q: usize, t: &Targets, n: usize) -> ArdBias {
    let var = (t.sq_norm / (n * t.d) as f64).max(1e-12);
    ArdBias {
        log_ell: vec![0.0; q],
        log_sf2: var.ln(),
        log_bias: (0.1 * var).ln(),
        log_white: (0.05 * var).ln(),
    }
}

/// Minimises `f` from `p0` with `optimizer` (at most `max_iters` iterations,
/// relative tolerance `f_tol`), reporting progress labelled `label` with the
/// current log likelihood.
pub fn optimise(
    label: &str,
    optimizer: Optimizer,
    max_iters: usize,
    f_tol: f64,
    f: impl Fn(&[f64]) -> Result<(f64, Vec<f64>), LearnError>,
    p0: &[f64],
) -> Result<Vec<f64>, LearnError> {
    let task = crate::learn::progress::start(label, max_iters as u64);
    let mut on_iter = |i: usize, f: f64| {
        if let Some(t) = &task {
            t.set(i as u64, &format!("{label} L {:.4e}", -f));
        }
    };
    let m = match optimizer {
        Optimizer::Scg => scg(
            f,
            p0,
            &ScgSettings {
                max_iters,
                x_tol: 1e-8,
                f_tol,
            },
            &mut on_iter,
        )?,
        Optimizer::Lbfgs => minimize(
            f,
            p0,
            &LbfgsSettings {
                max_iters,
                memory: 10,
                grad_tol: 1e-8,
                f_tol,
            },
            &mut on_iter,
        )?,
    };
    if let Some(t) = &task {
        t.finish();
    }
    tracing::info!(
        label,
        iters = m.iters,
        evals = m.evals,
        objective = m.f,
        stop = %m.stop,
        "GPLVM fitted"
    );
    Ok(m.x)
}

impl Reducer for Gplvm {
    fn fit(&mut self, y: &Points) -> Result<Points, LearnError> {
        let s = self.settings;
        let n = y.len();
        let q = s.dims;
        let mut init = self.init.take().ok_or_else(|| {
            LearnError::Invalid("this GPLVM was already fitted: make a new one to refit".into())
        })?;
        let x0 = init.fit(y)?;
        if x0.dim() != q {
            return Err(LearnError::Invalid(format!(
                "GPLVM of {q} latent dimensions started from a {}-dimensional embedding",
                x0.dim()
            )));
        }
        let x0 = Standardiser::fit(&x0).apply_all(&x0);
        let targets = Targets::new(y, s.rank);
        let bc = BcGram::new(y, s.bc_dims, s.bc_width)?;
        let (a0, b0) = bc.fit_weights(&x0, s.bc_ridge)?;
        let m = if n > s.exact_max {
            s.inducing.min(n)
        } else {
            0
        };
        let kern0 = initial_kernel(q, &targets, n);
        let problem = Problem {
            targets: &targets,
            n,
            q,
            m,
            bc: Some(&bc),
            jitter: 1e-6 * (kern0.sf2() + kern0.bias()),
        };
        let mut p0 = a0.as_slice().to_vec();
        p0.extend_from_slice(b0.as_slice());
        if m > 0 {
            let xs = bc.apply(&a0, &b0);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
            let mut idx = sample(&mut rng, n, m).into_vec();
            idx.sort_unstable();
            p0.extend_from_slice(xs.select(&idx).as_slice());
        }
        p0.extend(kern0.params());
        let f0 = problem.eval(&p0)?.0;
        let p = optimise(
            "gplvm",
            s.optimizer,
            s.max_iters,
            s.f_tol,
            |p| problem.eval(p),
            &p0,
        )?;
        let f1 = problem.eval(&p)?.0;
        let x = problem.latent(&p);
        let nl = problem.n_latent_params();
        self.kernel = ArdBias::from_params(&p[nl + m * q..]);
        let a = Points::new(n, q, p[..n * q].to_vec());
        let b = Points::new(bc.dims(), q, p[n * q..nl].to_vec());
        self.mapping = bc.finish(a, b);
        self.refinement = if s.refine_iters > 0 {
            Some(Refinement::new(
                x.clone(),
                &y.leading(s.refine_dims.clamp(1, y.dim())),
                self.kernel.clone(),
                s.refine_neighbors,
                s.refine_iters,
            )?)
        } else {
            None
        };
        self.objective = (f0, f1);
        Ok(x)
    }

    fn transform(&self, y: &[f64]) -> Result<Vec<f64>, LearnError> {
        let x0 = self.mapping.map(y)?;
        match &self.refinement {
            Some(r) => r.refine(y, x0),
            None => Ok(x0),
        }
    }

    fn inputs_used(&self) -> Option<usize> {
        let k = self.refinement.as_ref().map_or(0, Refinement::dims);
        Some(self.mapping.inputs.dim().max(k))
    }

    fn dim(&self) -> usize {
        self.settings.dims
    }
}
