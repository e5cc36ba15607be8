//! GP regression from reduced features to joint angles: inputs standardised,
//! outputs normalised, hyperparameters fitted (shared by all joints or one
//! kernel per joint), and the exact posterior mean solved on all training
//! points. The predictive σ conditions on the M training points with the
//! largest kernel value to the query (a per-query inducing set):
//! `σ² = k** − k_mᵀ (K_mm + σn² I)⁻¹ k_m + σn²`. Conditioning on a subset can
//! only raise the variance, so this never claims more certainty than the
//! exact posterior, equals it when M = N, and costs O(M³/6 + N) per sample
//! instead of the exact O(N²) (13 M multiply-adds at N = 3645).

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, Mat, Par};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::{LearnError, check_dim};
use super::hyper::{HyperSettings, fit_kernel};
use super::kernel::{SeKernel, exp_neg, exp_neg_all};
use super::linalg::{cholesky, cholesky_seq};
use super::points::{Points, clear_upper_simd_state};
use super::standardise::Standardiser;

/// How a GP is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpSettings {
    pub hyper: HyperSettings,
    /// One kernel for all outputs (true) or one per output.
    pub shared: bool,
    /// Nearest training points the predictive variance conditions on.
    pub variance_neighbors: usize,
    pub seed: u64,
}

/// Predicted outputs and their standard deviations, in output units.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    pub mean: Vec<f64>,
    pub sigma: Vec<f64>,
}

/// One kernel and the outputs it predicts.
#[derive(Debug, Clone, PartialEq)]
pub struct GpGroup {
    pub outputs: Vec<usize>,
    pub kernel: SeKernel,
    /// Standardised training inputs divided by the length scales.
    pub x: Points,
    /// `K⁻¹ y` per output of the group (N × |outputs|).
    pub alpha: Points,
    /// `|x_i|²` of every row of `x` (derived, for the distance product).
    sq_norms: Vec<f64>,
}

impl GpGroup {
    /// A group over scaled inputs `x` with weights `alpha`.
    pub fn new(outputs: Vec<usize>, kernel: SeKernel, x: Points, alpha: Points) -> Self {
        Self {
            sq_norms: x.sq_norms(),
            outputs,
            kernel,
            x,
            alpha,
        }
    }
}

/// A fitted GP regression.
#[derive(Debug, Clone, PartialEq)]
pub struct Gp {
    pub input: Standardiser,
    pub output: Standardiser,
    pub groups: Vec<GpGroup>,
    /// M of the predictive variance.
    pub variance_neighbors: usize,
}

/// What a fit did, for logs and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct GpFitReport {
    pub log_likelihoods: Vec<f64>,
    pub evaluations: usize,
    pub subset: usize,
}

impl Gp {
    /// Fits hyperparameters on a seeded subset, then solves on all of `x` (N×Q), `y` (N×m).
    pub fn fit(
        x: &Points,
        y: &Points,
        settings: &GpSettings,
    ) -> Result<(Self, GpFitReport), LearnError> {
        check_dim("GP outputs (rows)", x.len(), y.len())?;
        let input = Standardiser::fit(x);
        let output = Standardiser::fit(y);
        let (xs, ys) = (input.apply_all(x), output.apply_all(y));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
        let sets: Vec<Vec<usize>> = if settings.shared {
            vec![(0..y.dim()).collect()]
        } else {
            (0..y.dim()).map(|c| vec![c]).collect()
        };
        let mut report = GpFitReport {
            log_likelihoods: Vec::new(),
            evaluations: 0,
            subset: 0,
        };
        let mut kernels = Vec::new();
        for outputs in &sets {
            let yg = ys.columns(outputs);
            let fit = fit_kernel(&xs, &yg, &settings.hyper, &mut rng)?;
            report.log_likelihoods.push(fit.log_likelihood);
            report.evaluations += fit.evaluations;
            report.subset = fit.subset;
            kernels.push(fit.kernel);
        }
        let gp = Self::with_kernels(
            input,
            output,
            &xs,
            &ys,
            &sets,
            kernels,
            settings.variance_neighbors,
        )?;
        Ok((gp, report))
    }

    /// Solves with fixed kernels on standardised data (`sets[g]` are the outputs of `kernels[g]`).
    pub fn with_kernels(
        input: Standardiser,
        output: Standardiser,
        xs: &Points,
        ys: &Points,
        sets: &[Vec<usize>],
        kernels: Vec<SeKernel>,
        variance_neighbors: usize,
    ) -> Result<Self, LearnError> {
        let mut groups = Vec::new();
        for (outputs, kernel) in sets.iter().zip(kernels) {
            let yg = ys.columns(outputs);
            let k = kernel.matrix(xs);
            let (l, _) = cholesky(k.as_ref(), "GP kernel matrix (all training points)")?;
            drop(k);
            let alpha: Mat<f64> = l.solve(yg.to_mat());
            let x = kernel.scale(xs);
            groups.push(GpGroup::new(
                outputs.clone(),
                kernel,
                x,
                Points::from_mat(alpha.as_ref()),
            ));
        }
        Ok(Self {
            input,
            output,
            groups,
            variance_neighbors: variance_neighbors.max(1),
        })
    }

    pub fn input_dim(&self) -> usize {
        self.input.mean.len()
    }

    pub fn output_dim(&self) -> usize {
        self.output.mean.len()
    }

    /// Mean and σ (of a noisy observation) of every output at input `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Prediction, LearnError> {
        check_dim("GP input", self.input_dim(), x.len())?;
        let xs = self.input.apply(x);
        let m = self.output_dim();
        let mut mean = vec![0.0; m];
        let mut sigma = vec![0.0; m];
        let mut kx = Vec::new();
        for g in &self.groups {
            let xt = g.kernel.scale_one(&xs);
            let sf2 = g.kernel.sf2();
            g.x.sq_dists_to(&g.sq_norms, &xt, &mut kx);
            kx.iter_mut().for_each(|d2| *d2 *= 0.5);
            exp_neg_all(&mut kx);
            kx.iter_mut().for_each(|k| *k *= sf2);
            let mut acc = vec![0.0; g.outputs.len()];
            for (k, a) in kx.iter().zip(g.alpha.rows()) {
                for (s, a) in acc.iter_mut().zip(a) {
                    *s += k * a;
                }
            }
            let var = local_variance(g, &kx, self.variance_neighbors)?;
            for (&c, a) in g.outputs.iter().zip(acc) {
                mean[c] = a * self.output.scale[c] + self.output.mean[c];
                sigma[c] = var.sqrt() * self.output.scale[c];
            }
        }
        Ok(Prediction { mean, sigma })
    }
}

/// `σf² − k_mᵀ (K_mm + σn² I)⁻¹ k_m + σn²` over the `m` training points of
/// group `g` with the largest kernel values `kx` to the query.
fn local_variance(g: &GpGroup, kx: &[f64], m: usize) -> Result<f64, LearnError> {
    let mut idx: Vec<usize> = (0..kx.len()).collect();
    let m = m.min(idx.len());
    if m < idx.len() {
        idx.select_nth_unstable_by(m, |&a, &b| kx[b].total_cmp(&kx[a]));
        idx.truncate(m);
    }
    let sn2 = g.kernel.sn2();
    let sf2 = g.kernel.sf2();
    // Distances among the neighbours from their Gram matrix (one SIMD GEMM).
    let near = g.x.select(&idx);
    let mut gram = Mat::zeros(m, m);
    matmul(
        gram.as_mut(),
        Accum::Replace,
        near.as_mat(),
        near.as_mat().transpose(),
        1.0,
        Par::Seq,
    );
    clear_upper_simd_state();
    let mut k = Mat::zeros(m, m);
    for i in 0..m {
        let ni = g.sq_norms[idx[i]];
        for j in 0..i {
            let d2 = (ni + g.sq_norms[idx[j]] - 2.0 * gram[(i, j)]).max(0.0);
            let v = sf2 * exp_neg(0.5 * d2);
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
        k[(i, i)] = sf2 + sn2;
    }
    let (l, _) = cholesky_seq(k.as_ref(), "GP variance neighbourhood")?;
    let mut v = Mat::from_fn(m, 1, |i, _| kx[idx[i]]);
    solve_lower_triangular_in_place(l.as_ref(), v.as_mut(), Par::Seq);
    clear_upper_simd_state();
    let quad: f64 = (0..m).map(|i| v[(i, 0)] * v[(i, 0)]).sum();
    Ok((sf2 - quad).max(0.0) + sn2)
}
