//! GP regression from reduced features to joint angles: inputs standardised,
//! outputs normalised, hyperparameters fitted (shared by all joints or one
//! kernel per joint), the exact posterior mean solved on all training points,
//! and a predictive σ from M inducing points (DTC:
//! `σ² = k** − k*uᵀ (Kuu⁻¹ − Σ) k*u + σn²`, `Σ = (Kuu + σn⁻² Kuf Kfu)⁻¹`),
//! which costs O(M²) per sample instead of the exact O(N²), and equals the
//! exact variance when every training point is an inducing point.

use faer::Mat;
use faer::linalg::solvers::Solve;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::{LearnError, check_dim};
use super::hyper::{HyperSettings, fit_kernel};
use super::kernel::SeKernel;
use super::linalg::{cholesky, spd_inverse};
use super::points::{Points, sq_dist};
use super::standardise::Standardiser;

/// How a GP is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpSettings {
    pub hyper: HyperSettings,
    /// One kernel for all outputs (true) or one per output.
    pub shared: bool,
    /// Inducing points of the predictive variance.
    pub inducing: usize,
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
    /// Inducing inputs, scaled like `x`.
    pub u: Points,
    /// `Kuu⁻¹ − Σ`, M×M row-major.
    pub p: Vec<f64>,
}

/// A fitted GP regression.
#[derive(Debug, Clone, PartialEq)]
pub struct Gp {
    pub input: Standardiser,
    pub output: Standardiser,
    pub groups: Vec<GpGroup>,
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
            let yg = select_columns(&ys, outputs);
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
            settings.inducing,
            &mut rng,
        )?;
        Ok((gp, report))
    }

    /// Solves with fixed kernels on standardised data (`sets[g]` are the outputs of `kernels[g]`).
    #[allow(clippy::too_many_arguments)]
    pub fn with_kernels(
        input: Standardiser,
        output: Standardiser,
        xs: &Points,
        ys: &Points,
        sets: &[Vec<usize>],
        kernels: Vec<SeKernel>,
        inducing: usize,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Result<Self, LearnError> {
        let n = xs.len();
        let m = inducing.clamp(1, n);
        let mut u_idx = sample(rng, n, m).into_vec();
        u_idx.sort_unstable();
        let mut groups = Vec::new();
        for (outputs, kernel) in sets.iter().zip(kernels) {
            let yg = select_columns(ys, outputs);
            let k = kernel.matrix(xs);
            let (l, _) = cholesky(k.as_ref(), "GP kernel matrix (all training points)")?;
            drop(k);
            let alpha: Mat<f64> = l.solve(yg.to_mat());
            let p = dtc_matrix(&kernel, xs, &u_idx)?;
            groups.push(GpGroup {
                outputs: outputs.clone(),
                x: kernel.scale(xs),
                alpha: Points::from_mat(alpha.as_ref()),
                u: kernel.scale(&xs.select(&u_idx)),
                p,
                kernel,
            });
        }
        Ok(Self {
            input,
            output,
            groups,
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
            kx.clear();
            kx.extend(g.x.rows().map(|r| sf2 * (-0.5 * sq_dist(r, &xt)).exp()));
            let mut acc = vec![0.0; g.outputs.len()];
            for (k, a) in kx.iter().zip(g.alpha.rows()) {
                for (s, a) in acc.iter_mut().zip(a) {
                    *s += k * a;
                }
            }
            let ku: Vec<f64> =
                g.u.rows()
                    .map(|r| sf2 * (-0.5 * sq_dist(r, &xt)).exp())
                    .collect();
            let mu = ku.len();
            let mut quad = 0.0;
            for (i, ki) in ku.iter().enumerate() {
                let row = &g.p[i * mu..(i + 1) * mu];
                quad += ki * row.iter().zip(&ku).map(|(p, k)| p * k).sum::<f64>();
            }
            let var = (sf2 - quad).max(0.0) + g.kernel.sn2();
            for (&c, a) in g.outputs.iter().zip(acc) {
                mean[c] = a * self.output.scale[c] + self.output.mean[c];
                sigma[c] = var.sqrt() * self.output.scale[c];
            }
        }
        Ok(Prediction { mean, sigma })
    }
}

/// `Kuu⁻¹ − σn² (σn² Kuu + Kuf Kfu)⁻¹` for inducing points `u_idx` of `xs`.
fn dtc_matrix(kernel: &SeKernel, xs: &Points, u_idx: &[usize]) -> Result<Vec<f64>, LearnError> {
    let u = xs.select(u_idx);
    let mut kuu = kernel.cross(&u, &u);
    // Nearby inducing points make the noise-free Kuu nearly singular; a fixed
    // relative jitter keeps it factorisable without a warning every fit.
    for i in 0..u.len() {
        kuu[(i, i)] += 1e-8 * kernel.sf2();
    }
    let kuf = kernel.cross(&u, xs);
    let sn2 = kernel.sn2();
    let mut a = &kuf * kuf.transpose();
    for j in 0..u.len() {
        for i in 0..u.len() {
            a[(i, j)] += sn2 * kuu[(i, j)];
        }
    }
    let (lu, _) = cholesky(kuu.as_ref(), "GP inducing-point kernel matrix")?;
    let (la, _) = cholesky(a.as_ref(), "GP inducing-point posterior matrix")?;
    let kuu_inv = spd_inverse(&lu);
    let a_inv = spd_inverse(&la);
    let m = u.len();
    let mut p = Vec::with_capacity(m * m);
    for i in 0..m {
        for j in 0..m {
            p.push(kuu_inv[(i, j)] - sn2 * a_inv[(i, j)]);
        }
    }
    Ok(p)
}

fn select_columns(y: &Points, cols: &[usize]) -> Points {
    let data = y.rows().flat_map(|r| cols.iter().map(|&c| r[c])).collect();
    Points::new(y.len(), cols.len(), data)
}
