//! Encoding of each learned part (basis, reducers, GP, silhouettes, images)
//! into model-file sections, and decoding with shape checks, so a damaged
//! section is an error, never a panic or a silently wrong model.

use visroad_camera::{GrayImage, Picture, RgbImage};

use super::codec::{ReadResult, Reader, Writer};
use crate::learn::calibration::{Calibration, JointCalibration};
use crate::learn::gating::Neighbourhood;
use crate::learn::gplvm::backconstraint::BackConstraint;
use crate::learn::gplvm::kernel::ArdBias;
use crate::learn::gplvm::posterior::ViewPosterior;
use crate::learn::gplvm::refine::Refinement;
use crate::learn::{
    AnyMethod, AnyReducer, Basis, Gp, GpGroup, GpSettings, Gplvm, GplvmSettings, HyperSettings,
    Isomap, LbfgsSettings, LengthScales, Lle, Optimizer, Pca, PcaReducer, Pipeline, Points,
    ReducerKind, SeKernel, Sgplvm, SgplvmInit, SgplvmSettings, Silhouettes, Standardiser,
};

fn check(ok: bool, what: &str) -> ReadResult<()> {
    if ok {
        Ok(())
    } else {
        Err(format!("{what}: inconsistent sizes"))
    }
}

pub fn put_points(w: &mut Writer, p: &Points) {
    w.usize(p.len());
    w.usize(p.dim());
    w.f64s(p.as_slice());
}

pub fn get_points(r: &mut Reader<'_>, what: &str) -> ReadResult<Points> {
    let n = r.usize(what)?;
    let d = r.usize(what)?;
    let data = r.f64s(what)?;
    check(n.checked_mul(d) == Some(data.len()), what)?;
    Ok(Points::new(n, d, data))
}

fn put_standardiser(w: &mut Writer, s: &Standardiser) {
    w.f64s(&s.mean);
    w.f64s(&s.scale);
}

fn get_standardiser(r: &mut Reader<'_>, what: &str) -> ReadResult<Standardiser> {
    let mean = r.f64s(what)?;
    let scale = r.f64s(what)?;
    check(mean.len() == scale.len(), what)?;
    Ok(Standardiser { mean, scale })
}

fn put_kernel(w: &mut Writer, k: &SeKernel) {
    w.f64s(&k.log_ell);
    w.f64(k.log_sf2);
    w.f64(k.log_sn2);
}

fn get_kernel(r: &mut Reader<'_>) -> ReadResult<SeKernel> {
    let log_ell = r.f64s("GP kernel length scales")?;
    check(!log_ell.is_empty(), "GP kernel length scales")?;
    Ok(SeKernel {
        log_ell,
        log_sf2: r.f64("GP kernel")?,
        log_sn2: r.f64("GP kernel")?,
    })
}

fn put_gp(w: &mut Writer, gp: &Gp) {
    put_standardiser(w, &gp.input);
    put_standardiser(w, &gp.output);
    w.usize(gp.groups.len());
    for g in &gp.groups {
        w.usize(g.outputs.len());
        g.outputs.iter().for_each(|&o| w.usize(o));
        put_kernel(w, &g.kernel);
        put_points(w, &g.x);
        put_points(w, &g.alpha);
    }
    w.usize(gp.variance_neighbors);
}

fn get_gp(r: &mut Reader<'_>) -> ReadResult<Gp> {
    let input = get_standardiser(r, "GP input normalisation")?;
    let output = get_standardiser(r, "GP output normalisation")?;
    let n_groups = r.usize("GP groups")?;
    let mut groups = Vec::with_capacity(n_groups);
    for _ in 0..n_groups {
        let n_out = r.usize("GP group outputs")?;
        let outputs = (0..n_out)
            .map(|_| r.usize("GP group outputs"))
            .collect::<ReadResult<Vec<_>>>()?;
        let kernel = get_kernel(r)?;
        let x = get_points(r, "GP training inputs")?;
        let alpha = get_points(r, "GP weights")?;
        let q = input.mean.len();
        check(
            outputs.iter().all(|&o| o < output.mean.len())
                && x.dim() == q
                && alpha.len() == x.len()
                && alpha.dim() == outputs.len()
                && (kernel.log_ell.len() == 1 || kernel.log_ell.len() == q),
            "GP group",
        )?;
        groups.push(GpGroup::new(outputs, kernel, x, alpha));
    }
    let variance_neighbors = r.usize("GP variance neighbours")?;
    check(variance_neighbors >= 1, "GP variance neighbours")?;
    Ok(Gp {
        input,
        output,
        groups,
        variance_neighbors,
    })
}

fn put_settings(w: &mut Writer, s: &GpSettings) {
    w.u8(match s.hyper.kind {
        LengthScales::Iso => 0,
        LengthScales::Ard => 1,
    });
    w.usize(s.hyper.subset);
    w.usize(s.hyper.restarts);
    w.usize(s.hyper.lbfgs.max_iters);
    w.usize(s.hyper.lbfgs.memory);
    w.f64(s.hyper.lbfgs.grad_tol);
    w.f64(s.hyper.lbfgs.f_tol);
    w.u8(u8::from(s.shared));
    w.usize(s.variance_neighbors);
    w.u64(s.seed);
}

fn get_settings(r: &mut Reader<'_>) -> ReadResult<GpSettings> {
    let what = "GP settings";
    let kind = match r.u8(what)? {
        0 => LengthScales::Iso,
        1 => LengthScales::Ard,
        k => return Err(format!("{what}: unknown kernel kind {k}")),
    };
    Ok(GpSettings {
        hyper: HyperSettings {
            kind,
            subset: r.usize(what)?,
            restarts: r.usize(what)?,
            lbfgs: LbfgsSettings {
                max_iters: r.usize(what)?,
                memory: r.usize(what)?,
                grad_tol: r.f64(what)?,
                f_tol: r.f64(what)?,
            },
        },
        shared: r.u8(what)? != 0,
        variance_neighbors: r.usize(what)?,
        seed: r.u64(what)?,
    })
}

fn put_reducer(w: &mut Writer, red: &AnyReducer) {
    match red {
        AnyReducer::Pca(p) => {
            w.u8(0);
            w.usize(p.dims);
            w.f64s(&p.pca.mean);
            put_points(w, &p.pca.components);
            w.f64s(&p.pca.variances);
        }
        AnyReducer::Isomap(i) => {
            w.u8(1);
            w.usize(i.dims);
            w.usize(i.k);
            put_points(w, &i.train);
            w.f32s(&i.geodesic);
            put_points(w, &i.projection);
            w.f64s(&i.col_mean_sq);
            w.f64(i.grand_mean_sq);
        }
        AnyReducer::Lle(l) => {
            w.u8(2);
            w.usize(l.dims);
            w.usize(l.k);
            w.f64(l.reg);
            put_points(w, &l.train);
            put_points(w, &l.embedding);
        }
        // Kind 3 is a GPLVM without refinement (files written before it
        // existed), 4 one followed by its refinement.
        AnyReducer::Gplvm(g) => {
            w.u8(if g.refinement.is_some() { 4 } else { 3 });
            put_gplvm(w, g);
            if let Some(rf) = &g.refinement {
                w.usize(rf.iters);
                w.usize(rf.neighbors);
                w.f64s(&rf.centre);
                put_points(w, &rf.latents);
                put_points(w, &rf.inputs);
            }
        }
    }
}

fn put_gplvm(w: &mut Writer, g: &Gplvm) {
    w.u8(match g.init_kind {
        ReducerKind::Lle => 1,
        ReducerKind::Isomap => 2,
        _ => 0,
    });
    let s = &g.settings;
    for v in [
        s.dims,
        s.rank,
        s.max_iters,
        s.exact_max,
        s.inducing,
        s.bc_dims,
    ] {
        w.usize(v);
    }
    put_optimizer(w, s.optimizer);
    for v in [s.f_tol, s.bc_width, s.bc_ridge] {
        w.f64(v);
    }
    w.u64(g.seed);
    w.f64s(&g.kernel.params());
    put_back_constraint(w, &g.mapping);
    w.f64(g.objective.0);
    w.f64(g.objective.1);
}

fn put_back_constraint(w: &mut Writer, m: &BackConstraint) {
    put_points(w, &m.inputs);
    w.f64(m.gamma);
    put_points(w, &m.weights);
    put_points(w, &m.linear);
}

/// A back constraint to `q` latent columns over `dims` input coordinates.
fn get_back_constraint(r: &mut Reader<'_>, dims: usize, q: usize) -> ReadResult<BackConstraint> {
    let inputs = get_points(r, "GPLVM back-constraint inputs")?;
    let gamma = r.f64("GPLVM back-constraint width")?;
    let weights = get_points(r, "GPLVM back-constraint weights")?;
    let linear = get_points(r, "GPLVM back-constraint linear weights")?;
    check(
        weights.dim() == q
            && weights.len() == inputs.len()
            && inputs.dim() == dims
            && linear.len() == inputs.dim()
            && linear.dim() == q
            && gamma.is_finite()
            && gamma > 0.0,
        "GPLVM back constraint",
    )?;
    Ok(BackConstraint {
        inputs,
        gamma,
        weights,
        linear,
    })
}

fn get_gplvm(r: &mut Reader<'_>) -> ReadResult<Gplvm> {
    let what = "GPLVM";
    let init_kind = match r.u8(what)? {
        0 => ReducerKind::Pca,
        1 => ReducerKind::Lle,
        2 => ReducerKind::Isomap,
        k => return Err(format!("{what}: unknown start embedding {k}")),
    };
    let mut u = [0usize; 6];
    for v in &mut u {
        *v = r.usize(what)?;
    }
    let optimizer = get_optimizer(r, what)?;
    let (f_tol, bc_width, bc_ridge) = (r.f64(what)?, r.f64(what)?, r.f64(what)?);
    let settings = GplvmSettings {
        dims: u[0],
        rank: u[1],
        max_iters: u[2],
        exact_max: u[3],
        inducing: u[4],
        bc_dims: u[5],
        optimizer,
        f_tol,
        bc_width,
        bc_ridge,
        refine_iters: 0,
        refine_dims: 0,
        refine_neighbors: 0,
    };
    let seed = r.u64(what)?;
    let theta = r.f64s("GPLVM kernel")?;
    let q = settings.dims;
    check(q > 0 && theta.len() == ArdBias::n_params(q), what)?;
    let mapping = get_back_constraint(r, settings.bc_dims, q)?;
    let objective = (r.f64_or_nan(what)?, r.f64_or_nan(what)?);
    Ok(Gplvm {
        settings,
        seed,
        init_kind,
        init: None,
        kernel: ArdBias::from_params(&theta),
        mapping,
        refinement: None,
        objective,
    })
}

fn put_optimizer(w: &mut Writer, o: Optimizer) {
    w.u8(match o {
        Optimizer::Scg => 0,
        Optimizer::Lbfgs => 1,
    });
}

fn get_optimizer(r: &mut Reader<'_>, what: &str) -> ReadResult<Optimizer> {
    match r.u8(what)? {
        0 => Ok(Optimizer::Scg),
        1 => Ok(Optimizer::Lbfgs),
        k => Err(format!("{what}: unknown optimizer {k}")),
    }
}

fn put_sgplvm(w: &mut Writer, g: &Sgplvm) {
    let s = &g.settings;
    for v in [
        s.shared,
        s.private_image,
        s.private_angles,
        s.image_dims,
        s.max_iters,
        s.exact_max,
        s.inducing,
        s.bc_dims,
    ] {
        w.usize(v);
    }
    put_optimizer(w, s.optimizer);
    for v in [s.f_tol, s.bc_width, s.bc_ridge] {
        w.f64(v);
    }
    w.u64(g.seed);
    put_standardiser(w, &g.angles);
    put_back_constraint(w, &g.mapping);
    put_points(w, &g.latent);
    let p = &g.posterior;
    put_points(w, &p.inputs);
    w.f64s(&p.kernel.params());
    put_points(w, &p.weights);
    put_points(w, &p.cov);
    w.f64(g.objective.0);
    w.f64(g.objective.1);
}

fn get_sgplvm(r: &mut Reader<'_>) -> ReadResult<Sgplvm> {
    let what = "shared GPLVM";
    let mut u = [0usize; 8];
    for v in &mut u {
        *v = r.usize(what)?;
    }
    let optimizer = get_optimizer(r, what)?;
    let (f_tol, bc_width, bc_ridge) = (r.f64(what)?, r.f64(what)?, r.f64(what)?);
    let settings = SgplvmSettings {
        shared: u[0],
        private_image: u[1],
        private_angles: u[2],
        image_dims: u[3],
        init: SgplvmInit::Pca,
        max_iters: u[4],
        exact_max: u[5],
        inducing: u[6],
        bc_dims: u[7],
        optimizer,
        f_tol,
        bc_width,
        bc_ridge,
    };
    let seed = r.u64(what)?;
    let angles = get_standardiser(r, "shared GPLVM angle normalisation")?;
    let l = settings.layout();
    check(l.shared > 0, what)?;
    let mapping = get_back_constraint(r, settings.bc_dims, l.mapped())?;
    let latent = get_points(r, "shared GPLVM training latents")?;
    let inputs = get_points(r, "shared GPLVM angle-view inputs")?;
    let theta = r.f64s("shared GPLVM angle-view kernel")?;
    let weights = get_points(r, "shared GPLVM angle-view weights")?;
    let cov = get_points(r, "shared GPLVM angle-view covariance")?;
    let objective = (r.f64_or_nan(what)?, r.f64_or_nan(what)?);
    let q_angles = l.cols(1).len();
    check(
        !latent.is_empty()
            && latent.dim() == l.q()
            && inputs.dim() == q_angles
            && theta.len() == ArdBias::n_params(q_angles)
            && weights.len() == inputs.len()
            && weights.dim() == angles.mean.len()
            && cov.len() == inputs.len()
            && cov.dim() == inputs.len(),
        what,
    )?;
    Ok(Sgplvm {
        settings,
        seed,
        angles,
        mapping,
        latent,
        posterior: ViewPosterior {
            inputs,
            kernel: ArdBias::from_params(&theta),
            weights,
            cov,
        },
        objective,
    })
}

fn get_reducer(r: &mut Reader<'_>) -> ReadResult<AnyReducer> {
    match r.u8("reducer kind")? {
        0 => {
            let dims = r.usize("PCA reducer")?;
            let mean = r.f64s("PCA reducer mean")?;
            let components = get_points(r, "PCA reducer components")?;
            let variances = r.f64s("PCA reducer variances")?;
            check(
                components.dim() == mean.len()
                    && components.len() == dims
                    && variances.len() == dims,
                "PCA reducer",
            )?;
            Ok(AnyReducer::Pca(PcaReducer {
                dims,
                pca: Pca {
                    mean,
                    components,
                    variances,
                },
            }))
        }
        1 => {
            let dims = r.usize("Isomap")?;
            let k = r.usize("Isomap")?;
            let train = get_points(r, "Isomap training inputs")?;
            let geodesic = r.f32s("Isomap geodesic distances")?;
            let projection = get_points(r, "Isomap projection")?;
            let col_mean_sq = r.f64s("Isomap centring")?;
            let grand_mean_sq = r.f64("Isomap centring")?;
            let n = train.len();
            check(
                geodesic.len() == n * n
                    && projection.len() == n
                    && projection.dim() == dims
                    && col_mean_sq.len() == n
                    && k >= 1
                    && k <= n,
                "Isomap",
            )?;
            Ok(AnyReducer::Isomap(Isomap {
                dims,
                k,
                train,
                geodesic,
                projection,
                col_mean_sq,
                grand_mean_sq,
            }))
        }
        2 => {
            let dims = r.usize("LLE")?;
            let k = r.usize("LLE")?;
            let reg = r.f64("LLE")?;
            let train = get_points(r, "LLE training inputs")?;
            let embedding = get_points(r, "LLE embedding")?;
            check(
                embedding.len() == train.len()
                    && embedding.dim() == dims
                    && k >= 1
                    && k <= train.len(),
                "LLE",
            )?;
            Ok(AnyReducer::Lle(Lle {
                dims,
                k,
                reg,
                train,
                embedding,
            }))
        }
        3 => Ok(AnyReducer::Gplvm(Box::new(get_gplvm(r)?))),
        4 => {
            let mut g = get_gplvm(r)?;
            let what = "GPLVM refinement";
            let iters = r.usize(what)?;
            let neighbors = r.usize(what)?;
            let centre = r.f64s(what)?;
            let latents = get_points(r, "GPLVM refinement latents")?;
            let inputs = get_points(r, "GPLVM refinement inputs")?;
            check(
                iters > 0
                    && neighbors > 0
                    && !latents.is_empty()
                    && latents.dim() == g.settings.dims
                    && inputs.len() == latents.len()
                    && inputs.dim() == centre.len(),
                what,
            )?;
            g.settings.refine_iters = iters;
            g.settings.refine_dims = centre.len();
            g.settings.refine_neighbors = neighbors;
            g.refinement = Some(Refinement::from_parts(
                latents,
                inputs,
                centre,
                g.kernel.clone(),
                neighbors,
                iters,
            ));
            Ok(AnyReducer::Gplvm(Box::new(g)))
        }
        k => Err(format!("unknown reducer kind {k}")),
    }
}

/// The METH section: a kind byte, then the method.
pub fn put_method(w: &mut Writer, m: &AnyMethod) {
    match m {
        AnyMethod::Pipeline(p) => {
            w.u8(0);
            put_pipeline(w, p);
        }
        // Kind 1 is the shared GPLVM as files before `init` hold it (the
        // PCA start), so those files load and PCA-started models are
        // written as they were; kind 2 adds the start after it.
        AnyMethod::Shared(s) if s.settings.init == SgplvmInit::Pca => {
            w.u8(1);
            put_sgplvm(w, s);
        }
        AnyMethod::Shared(s) => {
            w.u8(2);
            put_sgplvm(w, s);
            w.u8(match s.settings.init {
                SgplvmInit::Pca => 0,
                SgplvmInit::Cca => 1,
            });
        }
    }
}

/// The METH section.
pub fn get_method(r: &mut Reader<'_>) -> ReadResult<AnyMethod> {
    match r.u8("method kind")? {
        0 => Ok(AnyMethod::Pipeline(get_pipeline(r)?)),
        1 => Ok(AnyMethod::Shared(get_sgplvm(r)?)),
        2 => {
            let mut s = get_sgplvm(r)?;
            s.settings.init = match r.u8("shared GPLVM start")? {
                0 => SgplvmInit::Pca,
                1 => SgplvmInit::Cca,
                k => return Err(format!("shared GPLVM start: unknown start {k}")),
            };
            Ok(AnyMethod::Shared(s))
        }
        k => Err(format!("unknown method kind {k}")),
    }
}

fn put_pipeline(w: &mut Writer, p: &Pipeline) {
    put_reducer(w, &p.reducer);
    put_settings(w, &p.settings);
    match &p.gp {
        Some(gp) => {
            w.u8(1);
            put_gp(w, gp);
        }
        None => w.u8(0),
    }
}

fn get_pipeline(r: &mut Reader<'_>) -> ReadResult<Pipeline> {
    let reducer = get_reducer(r)?;
    if crate::learn::Reducer::dim(&reducer) == 0 {
        return Err("reducer of dimension 0".into());
    }
    let settings = get_settings(r)?;
    let gp = match r.u8("GP present")? {
        0 => return Err("the pipeline has no fitted GP".into()),
        _ => get_gp(r)?,
    };
    check(
        gp.input_dim() == crate::learn::Reducer::dim(&reducer),
        "pipeline (GP input vs reducer output)",
    )?;
    Ok(Pipeline {
        reducer,
        gp: Some(gp),
        settings,
        report: None,
        embedding: None,
    })
}

pub fn put_basis(w: &mut Writer, b: &Basis) {
    w.f32s(&b.mean);
    w.f32s(&b.components);
    w.f64s(&b.variances);
}

pub fn get_basis(r: &mut Reader<'_>) -> ReadResult<Basis> {
    let mean = r.f32s("PCA basis mean")?;
    let components = r.f32s("PCA basis components")?;
    let variances = r.f64s("PCA basis variances")?;
    check(
        components.len() == mean.len() * variances.len(),
        "PCA basis",
    )?;
    Ok(Basis {
        mean,
        components,
        variances,
    })
}

pub fn put_silhouettes(w: &mut Writer, s: &Silhouettes) {
    w.u32(s.width);
    w.u32(s.height);
    w.u64s(&s.words);
}

pub fn get_silhouettes(r: &mut Reader<'_>) -> ReadResult<Silhouettes> {
    let width = r.u32("silhouettes")?;
    let height = r.u32("silhouettes")?;
    let words = r.u64s("silhouette bits")?;
    let s = Silhouettes {
        width,
        height,
        words,
    };
    check(
        s.words
            .len()
            .is_multiple_of((2 * s.words_per_image()).max(1)),
        "silhouettes",
    )?;
    Ok(s)
}

/// Width, height and the pixels: one byte each (gray) or three (RGB), so
/// the length tells which and gray files of before colour still read.
pub fn put_image(w: &mut Writer, img: &Picture) {
    w.u32(img.width());
    w.u32(img.height());
    w.bytes(img.bytes());
}

pub fn get_image(r: &mut Reader<'_>, what: &str) -> ReadResult<Picture> {
    let width = r.u32(what)?;
    let height = r.u32(what)?;
    let pixels = r.bytes(what)?.to_vec();
    let px = width as usize * height as usize;
    let err = |e: visroad_camera::FrameError| format!("{what}: {e}");
    if pixels.len() == 3 * px && px > 0 {
        return Ok(Picture::Rgb(
            RgbImage::from_vec(width, height, pixels).map_err(err)?,
        ));
    }
    Ok(Picture::Gray(
        GrayImage::from_vec(width, height, pixels).map_err(err)?,
    ))
}

/// The HOOD section: the training inputs and their spacing (the angles are
/// the NODE section's, not stored twice).
pub fn put_neighbourhood(w: &mut Writer, h: &Neighbourhood) {
    put_points(w, h.inputs());
    w.f64(h.typical_nn());
}

/// The HOOD section of a model whose training configurations are `nodes`
/// and whose basis has `basis_dims` coordinates.
pub fn get_neighbourhood(
    r: &mut Reader<'_>,
    nodes: &Points,
    basis_dims: usize,
) -> ReadResult<Neighbourhood> {
    let what = "gating neighbourhood";
    let inputs = get_points(r, "gating training inputs")?;
    // NaN (no spacing measured) only ever refuses; an infinite or negative
    // spacing would accept anything, and is refused here.
    let typical = r.f64_or_nan(what)?;
    check(
        inputs.dim() >= 1
            && inputs.dim() <= basis_dims
            && (typical.is_nan() || (typical.is_finite() && typical >= 0.0)),
        what,
    )?;
    Neighbourhood::from_parts(inputs, nodes.clone(), typical).ok_or_else(|| {
        format!(
            "{what}: training inputs for {} training configurations",
            nodes.len()
        )
    })
}

pub fn put_calibration(w: &mut Writer, c: &Calibration) {
    w.u32(c.joints().len() as u32);
    for j in c.joints() {
        w.f64(j.scale);
        w.f64(j.wide);
    }
}

/// The CALI section of a model that learns `joints` joints.
pub fn get_calibration(r: &mut Reader<'_>, joints: usize) -> ReadResult<Calibration> {
    let what = "σ calibration";
    let n = r.u32(what)? as usize;
    check(n == joints, what)?;
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(JointCalibration {
            scale: r.f64(what)?,
            wide: r.f64(what)?,
        });
    }
    Calibration::from_joints(v)
        .ok_or_else(|| format!("{what}: a scale that is not positive or a 95.4 % width below 1"))
}
