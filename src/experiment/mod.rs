//! The report's Table 3.1 as a library call: methods fitted on the training
//! part of a [`Split`] and scored on its test part, or a trained model
//! scored on one. The command line (`visroad eval`) parses, calls
//! [`evaluate`] and prints; training shares the [`data`] helpers.

pub mod calibrate;
pub mod data;
pub mod gating;
mod score;
mod split;
pub mod task_space;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context as _;

pub use calibrate::HeldOut;
pub use score::Scored;
pub use split::{Part, Split, Validation, model_test_pairs};

use crate::config::{Config, ConfigSource};
use crate::error::BadInput;
use crate::learn::calibration::Calibration;
use crate::learn::features::Source;
use crate::learn::gating::{Neighbourhood, Rule};
use crate::learn::metrics::MethodReport;
use crate::learn::setup::{METHODS, basis_sketch, method};
use crate::learn::{Basis, Method, Model, Points};
use data::{Stages, angles, project};
use gating::{Gating, gate};
use score::score;
use task_space::TipErrors;

/// What is evaluated.
pub enum Fit {
    /// Fit and compare these methods (names of [`METHODS`]).
    Compare(Vec<String>),
    /// Score the model in this file.
    Model(PathBuf),
}

/// One evaluation, as `visroad eval` takes it.
pub struct Request<'a> {
    /// Split for protocol (a) or validation; all of it trains for protocol (b).
    pub dataset: &'a Path,
    /// The independent test dataset of protocol (b).
    pub test_dataset: Option<&'a Path>,
    pub validation: Option<Validation>,
    pub source: Source,
    pub fit: Fit,
    /// Judge every test estimate by the daemon's acceptance rule ([`gating`]).
    pub gating: bool,
}

/// One method's outcome.
pub struct MethodResult {
    pub report: MethodReport,
    pub scored: Scored,
    /// The method's embedding of the training pairs, if it has a latent space.
    pub training_latent: Option<Points>,
    pub tip: TipErrors,
    /// How the acceptance rule did, when asked for.
    pub gating: Option<Gating>,
    /// The σ calibration fitted on held-out training pairs (methods fitted
    /// here, unless `learn.sigma_calibration` is off).
    pub calibration: Option<HeldOut>,
}

/// Calibrates the scored σ with `c` and reports the coverage before and
/// after (after: within σ' and within the 95.4 % interval `c` states).
fn apply_calibration(c: &Calibration, report: &mut MethodReport, scored: &mut Scored) {
    if c.is_identity() {
        return;
    }
    for s in &mut scored.sigma {
        c.apply(s);
    }
    let [c1, c2] = c.coverages(&scored.truth, &scored.pred, &scored.sigma);
    report.raw_coverage_1sigma = Some(report.coverage_1sigma);
    report.raw_coverage_2sigma = Some(report.coverage_2sigma);
    (report.coverage_1sigma, report.coverage_2sigma) = (c1, c2);
}

/// Everything an evaluation found.
pub struct Evaluation {
    pub methods: Vec<MethodResult>,
    pub split: Split,
    /// Pairs the methods were fitted on (the model's nodes, for a model).
    pub n_train: usize,
    /// Learned-joint angles of the training pairs (the model's nodes, for a model).
    pub train_angles: Points,
    /// Basis coordinates of the training pairs (when methods were fitted here).
    pub train_inputs: Option<Points>,
    pub stages: Stages,
}

/// Runs `req` under `cfg` (a model is scored under its stored configuration);
/// `fitted` hears of each method as soon as it is scored.
pub fn evaluate(
    cfg: &Config,
    req: &Request,
    fitted: &mut dyn FnMut(&MethodReport),
) -> anyhow::Result<Evaluation> {
    let mut stages = Stages::default();
    match &req.fit {
        Fit::Model(path) => {
            let run_cfg = cfg;
            let model = stages.run("load", || Model::load(path).map_err(Into::into))?;
            let cfg =
                Config::from_stored_toml(&model.config_toml, ConfigSource::File(path.clone()))
                    .with_context(|| {
                        format!("the configuration stored in model {}", path.display())
                    })?;
            model.check_nodes(&cfg.arm, path)?;
            if cfg.n_learned() != model.n_joints() {
                return Err(BadInput(format!(
                    "model {} is inconsistent: its config learns {} joints, its nodes have {}",
                    path.display(),
                    cfg.n_learned(),
                    model.n_joints()
                ))
                .into());
            }
            let split = split::make_split(
                &cfg,
                req.dataset,
                req.test_dataset,
                req.validation,
                req.source,
            )
            .with_context(|| {
                format!(
                    "the dataset must match model {} ({} learned joints)",
                    path.display(),
                    model.n_joints()
                )
            })?;
            let name = model.pipeline.name();
            let (mut report, mut scored) =
                score(&name, &model.pipeline, &model.basis, &split.test)?;
            apply_calibration(&model.calibration, &mut report, &mut scored);
            fitted(&report);
            // The rule with this run's thresholds (as the daemon applies
            // them) against the training inputs the model stores.
            let gating = req.gating.then(|| {
                gate(
                    &cfg,
                    &Rule::from_config(run_cfg),
                    &model.neighbourhood,
                    &scored,
                )
            });
            let result = MethodResult {
                report,
                tip: TipErrors::of(&cfg, &scored.truth, &scored.pred),
                scored,
                training_latent: model.pipeline.training_latent().cloned(),
                gating,
                calibration: None,
            };
            Ok(Evaluation {
                methods: vec![result],
                split,
                n_train: model.nodes.len(),
                train_angles: model.nodes,
                train_inputs: None,
                stages,
            })
        }
        Fit::Compare(names) => {
            if let Some(name) = names.iter().find(|n| !METHODS.contains(&n.as_str())) {
                return Err(BadInput(format!(
                    "--compare: unknown method `{name}`; expected some of {}",
                    METHODS.join(",")
                ))
                .into());
            }
            let split = split::make_split(
                cfg,
                req.dataset,
                req.test_dataset,
                req.validation,
                req.source,
            )?;
            let train = &split.train;
            let n = train.pairs.len();
            let basis = stages.run("basis", || {
                Ok(Basis::fit(
                    &train.features.select_rows(&train.pairs),
                    n,
                    train.features.dim,
                    cfg.learn.basis_dims.min(n - 1),
                    &basis_sketch(cfg),
                )?)
            })?;
            let y = stages.run("projection", || {
                project(&basis, &train.features, &train.pairs)
            })?;
            let target = angles(&train.dataset, &train.pairs);
            let rule = Rule::from_config(cfg);
            let mut methods = Vec::new();
            for name in names {
                let mut m = method(cfg, name)?;
                let held = stages.run(&format!("{name} σ calibration"), || {
                    calibrate::held_out(cfg, method(cfg, name)?.as_mut(), &y, &target, &train.pairs)
                        .with_context(|| format!("calibrating the σ of {name}"))
                })?;
                let t = Instant::now();
                stages.run(name, || {
                    m.fit(&y, &target)
                        .with_context(|| format!("fitting {name}"))
                })?;
                let fit_s = t.elapsed().as_secs_f64();
                let (mut report, mut scored) = score(name, m.as_ref(), &basis, &split.test)?;
                report.fit_s = Some(fit_s);
                if let Some(h) = &held {
                    apply_calibration(&h.calibration, &mut report, &mut scored);
                }
                fitted(&report);
                let gating = req.gating.then(|| {
                    let dims = scored.input.first().map_or(0, Vec::len);
                    let hood = Neighbourhood::new(&y, &target, dims);
                    gate(cfg, &rule, &hood, &scored)
                });
                methods.push(MethodResult {
                    report,
                    tip: TipErrors::of(cfg, &scored.truth, &scored.pred),
                    scored,
                    training_latent: m.training_latent().cloned(),
                    gating,
                    calibration: held,
                });
            }
            Ok(Evaluation {
                methods,
                split,
                n_train: n,
                train_angles: target,
                train_inputs: Some(y),
                stages,
            })
        }
    }
}
