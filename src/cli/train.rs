//! `visroad train`: front end over a labelled dataset, seeded train/test
//! split, PCA basis, reducer and GP fitted on the training part, one model
//! file written with everything the online side needs.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use super::Context;
use super::exit::BadInput;
use visroad::bundle::{build_roadmap, describe};
use visroad::experiment::calibrate::held_out;
use visroad::experiment::data::{Stages, angles, dataset_features, project};
use visroad::learn::features::Source;
use visroad::learn::gating::Neighbourhood;
use visroad::learn::setup::{basis_sketch, split, split_sizes, stored_method};
use visroad::learn::{AnyMethod, Basis, Gp, Method, Model, Reducer, ReducerKind};
use visroad::plan::ROADMAP_TAG;

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Labelled dataset (image-folder format).
    #[arg(long, value_name = "DIR")]
    dataset: PathBuf,
    /// Reducer between the PCA basis and the GP, or `sgplvm` (the shared
    /// GPLVM, which predicts the angles itself) [default: learn.reducer].
    #[arg(long, value_enum)]
    reducer: Option<ReducerKind>,
    /// Reduced dimension [default: learn.dims; learn.gplvm.dims for the gplvm-* reducers].
    #[arg(long, value_name = "N")]
    dims: Option<usize>,
    /// Training pairs of the seeded split [default: learn.train when the
    /// dataset holds learn.train + learn.test pairs, else 84 %].
    #[arg(long, value_name = "N", requires = "test")]
    train: Option<usize>,
    /// Test pairs held out of the seeded split [default: learn.test, else 16 %].
    #[arg(long, value_name = "N", requires = "train")]
    test: Option<usize>,
    /// Use the dataset's ground-truth masks instead of background subtraction.
    #[arg(long)]
    masks: bool,
    /// Output model file.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

pub fn run(ctx: &Context, args: TrainArgs) -> anyhow::Result<()> {
    let mut cfg = ctx.config.clone();
    let mut overrides = Vec::new();
    if let Some(d) = args.dims {
        if d == 0 || d > cfg.learn.basis_dims {
            return Err(BadInput(format!(
                "--dims {d}: expected 1 to learn.basis_dims ({})",
                cfg.learn.basis_dims
            ))
            .into());
        }
        // --dims is the reduced dimension of whichever reducer is trained.
        cfg.learn.dims = d;
        cfg.learn.gplvm.dims = d;
        overrides.push(format!("dims = {d}"));
    }
    let kind = args.reducer.unwrap_or(cfg.learn.reducer);
    overrides.push(format!("reducer = \"{}\"", kind.name()));
    let source = if args.masks {
        Source::Masks
    } else {
        Source::Frames
    };
    let mut stages = Stages::default();
    let (ds, set) = stages.run("front end", || {
        dataset_features(&cfg, &args.dataset, source)
    })?;
    let (n_train, n_test) = match (args.train, args.test) {
        (Some(a), Some(b)) => (a, b),
        _ => split_sizes(&cfg, ds.len()),
    };
    if n_train < 2 || n_train + n_test > ds.len() {
        return Err(BadInput(format!(
            "--train {n_train} --test {n_test}: the dataset {} has {} pairs; need at least 2 for training and train + test ≤ pairs",
            args.dataset.display(),
            ds.len()
        ))
        .into());
    }
    let (train_idx, _) = split(ds.len(), n_train, n_test, cfg.seeds.learn_split);
    let basis = stages.run("basis", || {
        let dims = cfg.learn.basis_dims.min(n_train - 1);
        Ok(Basis::fit(
            &set.select_rows(&train_idx),
            n_train,
            set.dim,
            dims,
            &basis_sketch(&cfg),
        )?)
    })?;
    let y = stages.run("projection", || project(&basis, &set, &train_idx))?;
    let target = angles(&ds, &train_idx);
    let mut method = stored_method(&cfg, kind);
    let fitted = match &mut method {
        AnyMethod::Pipeline(p) => {
            let x = stages.run(kind.name(), || {
                p.reducer
                    .fit(&y)
                    .with_context(|| format!("fitting the {} reducer", kind.name()))
            })?;
            let (gp, report) = stages.run("GP", || {
                Gp::fit(&x, &target, &p.settings).context("fitting the GP")
            })?;
            p.gp = Some(gp);
            format!(
                "{} (dims {}); GP log-likelihood {:.1} on a {}-point subset ({} evaluations)",
                kind.name(),
                p.reducer.dim(),
                report.log_likelihoods.iter().sum::<f64>(),
                report.subset,
                report.evaluations
            )
        }
        AnyMethod::Shared(s) => {
            stages.run(kind.name(), || {
                s.fit(&y, &target)
                    .context("fitting the shared GPLVM (sgplvm)")
            })?;
            format!(
                "sgplvm (latent {} = {} shared + {} image + {} angle); log likelihood {:.1} → {:.1}",
                s.settings.layout().q(),
                s.settings.shared,
                s.settings.private_image,
                s.settings.private_angles,
                -s.objective.0,
                -s.objective.1
            )
        }
    };
    // σ corrected on training pairs a second copy of the method never saw.
    let held = stages.run("σ calibration", || {
        held_out(
            &cfg,
            &mut stored_method(&cfg, kind),
            &y,
            &target,
            &train_idx,
        )
        .context("calibrating σ on held-out training pairs")
    })?;
    // What goal acceptance compares a goal's input with: the training
    // inputs in the coordinates the method reads.
    let neighbourhood = stages.run("neighbourhood", || {
        Ok(Neighbourhood::new(
            &y,
            &target,
            method.inputs_used().unwrap_or(y.dim()),
        ))
    })?;
    let (roadmap, built) = stages.run("roadmap", || {
        // With plan.report_space = "image" the report graph clusters the
        // same inputs.
        build_roadmap(&cfg, &target, neighbourhood.inputs())
            .context("building the roadmap over the training configurations")
    })?;
    let backgrounds = ds.background_pair()?;
    if backgrounds.is_none() {
        tracing::warn!(
            "the dataset has no background frames: `visroad estimate` will refuse this model"
        );
    }
    let mut config_toml = ctx.config_text.clone();
    config_toml.push_str(&format!(
        "\n# visroad train overrides: {}\n",
        overrides.join(", ")
    ));
    let model = Model {
        config_toml,
        backgrounds,
        basis,
        pipeline: method,
        nodes: target,
        silhouettes: set.silhouettes.select(&train_idx),
        neighbourhood,
        calibration: held
            .as_ref()
            .map(|h| h.calibration.clone())
            .unwrap_or_default(),
        extra: [(ROADMAP_TAG, roadmap.to_bytes())].into(),
    };
    stages.run("write", || model.save(&args.out).map_err(Into::into))?;
    let size = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    println!(
        "trained {fitted} on {n_train} of {} pairs of {} ({n_test} held out for `visroad eval --model`)",
        ds.len(),
        args.dataset.display(),
    );
    match &held {
        Some(h) => println!(
            "σ calibrated on {} held-out training pairs (learn.sigma_calibration = \"{}\"): σ × {:?}, 95.4 % interval ± {:?} σ'; held-out errors in σ / 2σ {:.1} / {:.1} % → in σ' / the interval {:.1} / {:.1} %",
            h.held_out_pairs,
            format!("{:?}", cfg.learn.sigma_calibration).to_lowercase(),
            round2(h.calibration.joints().iter().map(|j| j.scale)),
            round2(h.calibration.joints().iter().map(|j| j.wide)),
            100.0 * h.coverage_before[0],
            100.0 * h.coverage_before[1],
            100.0 * h.coverage_after[0],
            100.0 * h.coverage_after[1],
        ),
        None => println!("σ not calibrated (learn.sigma_calibration = \"off\")"),
    }
    println!("roadmap: {}", describe(&built));
    println!("wrote {} ({:.1} MB)", args.out.display(), size as f64 / 1e6);
    println!("stages: {}", stages.summary());
    Ok(())
}

fn round2(v: impl Iterator<Item = f64>) -> Vec<f64> {
    v.map(|x| (x * 100.0).round() / 100.0).collect()
}
