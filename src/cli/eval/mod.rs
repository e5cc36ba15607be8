//! `visroad eval`: the report's Table 3.1. Each method is fitted on the
//! training part and scored on the test part: protocol (a) a seeded random
//! split of one dataset; protocol (b) all of one dataset for training and an
//! independent dataset for testing (`--test-dataset`); `--validation` scores
//! on a split of the training part instead (for tuning, never the test set),
//! of random pairs or of whole trajectory segments.

mod points;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use serde::Serialize;

use crate::cli::Context;
use crate::cli::exit::BadInput;
use crate::cli::learn_data::{Stages, angles, dataset_features, project};
use points::Scored;
use visroad::config::{Config, ConfigSource};
use visroad::dataset::Dataset;
use visroad::learn::features::{FeatureSet, Source};
use visroad::learn::metrics::{MethodReport, summarize};
use visroad::learn::plots;
use visroad::learn::setup::{METHODS, basis_sketch, method, split, split_segments, split_sizes};
use visroad::learn::{Basis, Method, Model, Points};
use visroad::plan::kmeans::kmeans;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Labelled dataset: split into train/test (protocol a), or all of it for
    /// training when --test-dataset is given (protocol b).
    #[arg(long, value_name = "DIR")]
    dataset: PathBuf,
    /// Independent test dataset (protocol b).
    #[arg(long, value_name = "DIR2")]
    test_dataset: Option<PathBuf>,
    /// Evaluate a trained model (on the test part of its split of DIR, or on DIR2).
    #[arg(long, value_name = "FILE", conflicts_with = "compare")]
    model: Option<PathBuf>,
    /// Methods to fit and compare, comma-separated (knn, pca, isomap, lle,
    /// gplvm-pca, gplvm-lle, gplvm-isomap, sgplvm).
    #[arg(long, value_delimiter = ',', default_value = "knn,pca,isomap,lle")]
    compare: Vec<String>,
    /// Score on a validation split of the training part (learn.validation_fraction)
    /// instead of the test set: the protocol for tuning settings.
    #[arg(long, conflicts_with_all = ["test_dataset", "model"])]
    validation: bool,
    /// With --validation: hold out whole trajectory segments (runs of
    /// dataset.frames_per_configuration consecutive pairs, a seeded choice
    /// holding learn.validation_fraction of the training pairs) instead of
    /// random pairs, so validation inputs lie away from the training
    /// trajectories (a proxy for protocol b).
    #[arg(long, requires = "validation")]
    validation_segments: bool,
    /// Use the datasets' ground-truth masks instead of background subtraction.
    #[arg(long)]
    masks: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Write PNG plots into this folder: predicted vs true per joint, error
    /// comparison, and per method with a latent space a 3-D scatter of its
    /// training embedding's first three dimensions coloured by k-means
    /// cluster of the training angles.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// k-means clusters of the training angles colouring the latent scatter plots.
    #[arg(long, value_name = "K", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=64))]
    plot_clusters: u32,
    /// Write per-pair CSVs into this folder (per method: each test pair's true
    /// and predicted angles, σ, nearest training pair and latent point; the
    /// training latent points), to see where the large errors are.
    #[arg(long, value_name = "DIR", conflicts_with = "model")]
    points: Option<PathBuf>,
}

#[derive(Serialize)]
struct EvalJson<'a> {
    methods: &'a [MethodReport],
    n_train: usize,
    n_test: usize,
    protocol: String,
}

/// Training and test inputs of one protocol.
struct Split {
    train: (Dataset, FeatureSet, Vec<usize>),
    test: (Dataset, FeatureSet, Vec<usize>),
    protocol: String,
}

fn make_split(cfg: &Config, args: &EvalArgs, source: Source, quiet: bool) -> anyhow::Result<Split> {
    let (ds, set) = dataset_features(cfg, &args.dataset, source, quiet)?;
    let front = match source {
        Source::Frames => format!("{:?} over the frames", cfg.vision.subtractor).to_lowercase(),
        Source::Masks => "ground-truth masks".into(),
    };
    if let Some(dir2) = &args.test_dataset {
        let (ds2, set2) = dataset_features(cfg, dir2, source, quiet)?;
        let all: Vec<usize> = (0..ds.len()).collect();
        let all2: Vec<usize> = (0..ds2.len()).collect();
        let protocol = format!(
            "(b) train on all {} pairs of {}, test on all {} pairs of {}; features: {front}",
            ds.len(),
            args.dataset.display(),
            ds2.len(),
            dir2.display()
        );
        return Ok(Split {
            train: (ds, set.clone(), all),
            test: (ds2, set2, all2),
            protocol,
        });
    }
    let (n_train, n_test) = split_sizes(cfg, ds.len());
    if n_train < 2 || n_test == 0 {
        return Err(BadInput(format!(
            "dataset {} has only {} pairs: too few to split",
            args.dataset.display(),
            ds.len()
        ))
        .into());
    }
    let (train, test) = split(ds.len(), n_train, n_test, cfg.seeds.learn_split);
    if args.validation {
        let seed = cfg.seeds.learn_split ^ 0x5eed;
        let fraction = cfg.learn.validation_fraction;
        let (fit, val, kind) = if args.validation_segments {
            let len = cfg.dataset.frames_per_configuration as usize;
            let (fit, val) = split_segments(&train, len, fraction, seed);
            (fit, val, format!("by {len}-pair trajectory segments"))
        } else {
            let n_val = ((train.len() as f64) * fraction).round() as usize;
            let (a, b) = split(train.len(), train.len() - n_val, n_val, seed);
            let fit: Vec<usize> = a.iter().map(|&i| train[i]).collect();
            let val: Vec<usize> = b.iter().map(|&i| train[i]).collect();
            (fit, val, "of random pairs".into())
        };
        if fit.len() < 2 || val.is_empty() {
            return Err(BadInput(format!(
                "dataset {}: a validation split of {} training pairs leaves {} to fit and {} to validate",
                args.dataset.display(),
                train.len(),
                fit.len(),
                val.len()
            ))
            .into());
        }
        let protocol = format!(
            "validation: {} / {} seeded split {kind} of the {} training pairs of {} (test pairs unused); features: {front}",
            fit.len(),
            val.len(),
            train.len(),
            args.dataset.display()
        );
        return Ok(Split {
            train: (ds.clone(), set.clone(), fit),
            test: (ds, set, val),
            protocol,
        });
    }
    let protocol = format!(
        "(a) seeded random split of {}: {} train / {} test; features: {front}",
        args.dataset.display(),
        train.len(),
        test.len()
    );
    Ok(Split {
        train: (ds.clone(), set.clone(), train),
        test: (ds, set, test),
        protocol,
    })
}

/// Predicts every test pair (timing the two steps) and scores the method.
fn score(
    name: &str,
    m: &dyn Method,
    basis: &Basis,
    test: &(Dataset, FeatureSet, Vec<usize>),
) -> anyhow::Result<(MethodReport, Scored)> {
    let (ds, set, idx) = test;
    let (mut t_transform, mut t_predict) = (0.0, 0.0);
    let mut s = Scored {
        truth: idx.iter().map(|&k| ds.angles(k).to_vec()).collect(),
        pred: Vec::with_capacity(idx.len()),
        sigma: Vec::with_capacity(idx.len()),
        latent: Vec::with_capacity(idx.len()),
        input: Vec::with_capacity(idx.len()),
    };
    for &k in idx {
        let t0 = Instant::now();
        let y = basis.project_first(set.row(k), m.inputs_used())?;
        let x = m.transform(&y)?;
        let t1 = Instant::now();
        let p = m.predict_latent(&x)?;
        t_transform += (t1 - t0).as_secs_f64();
        t_predict += t1.elapsed().as_secs_f64();
        s.pred.push(p.mean);
        s.sigma.push(p.sigma);
        s.latent.push(x);
        s.input.push(y);
    }
    let mut r = summarize(name, &s.truth, &s.pred, &s.sigma);
    let n = idx.len().max(1) as f64;
    r.transform_us_per_sample = 1e6 * t_transform / n;
    r.predict_us_per_sample = 1e6 * t_predict / n;
    Ok((r, s))
}

pub fn run(ctx: &Context, args: EvalArgs) -> anyhow::Result<()> {
    let source = if args.masks {
        Source::Masks
    } else {
        Source::Frames
    };
    let mut stages = Stages::default();
    let mut reports = Vec::new();
    let mut predictions = Vec::new();
    // Training embeddings (method, latent points) and the training angles, for the scatter plots.
    let mut latents: Vec<(String, Points)> = Vec::new();
    let keep_latent = |latents: &mut Vec<(String, Points)>, m: &dyn Method| {
        if let (Some(_), Some(x)) = (&args.plots, m.training_latent()) {
            latents.push((m.name(), x.clone()));
        }
    };
    let (split, n_train, train_angles) = if let Some(path) = &args.model {
        let model = stages.run("load", || Model::load(path).map_err(Into::into))?;
        let cfg = Config::from_stored_toml(&model.config_toml, ConfigSource::File(path.clone()))
            .with_context(|| format!("the configuration stored in model {}", path.display()))?;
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
        let split = make_split(&cfg, &args, source, ctx.quiet).with_context(|| {
            format!(
                "the dataset must match model {} ({} learned joints)",
                path.display(),
                model.n_joints()
            )
        })?;
        let (r, s) = score(
            &model.pipeline.name(),
            &model.pipeline,
            &model.basis,
            &split.test,
        )?;
        reports.push(r);
        predictions.push(s.pred);
        keep_latent(&mut latents, &model.pipeline);
        (split, model.nodes.len(), model.nodes)
    } else {
        for name in &args.compare {
            if !METHODS.contains(&name.as_str()) {
                return Err(BadInput(format!(
                    "--compare: unknown method `{name}`; expected some of {}",
                    METHODS.join(",")
                ))
                .into());
            }
        }
        let cfg = &ctx.config;
        let split = make_split(cfg, &args, source, ctx.quiet)?;
        let (_, set, train_idx) = &split.train;
        let n = train_idx.len();
        let basis = stages.run("basis", || {
            Ok(Basis::fit(
                &set.select_rows(train_idx),
                n,
                set.dim,
                cfg.learn.basis_dims.min(n - 1),
                &basis_sketch(cfg),
            )?)
        })?;
        let y = stages.run("projection", || project(&basis, set, train_idx))?;
        let target = angles(&split.train.0, train_idx);
        for name in &args.compare {
            let mut m = method(cfg, name)?;
            let t = Instant::now();
            stages.run(name, || {
                m.fit(&y, &target)
                    .with_context(|| format!("fitting {name}"))
            })?;
            let fit_s = t.elapsed().as_secs_f64();
            let (mut r, s) = score(name, m.as_ref(), &basis, &split.test)?;
            r.fit_s = Some(fit_s);
            if !ctx.quiet && !args.json {
                eprintln!("{name}: mean {:.3}° (fit {fit_s:.1} s)", r.mean_deg);
            }
            if let Some(dir) = &args.points {
                points::write(
                    dir,
                    name,
                    &s,
                    &split.test.2,
                    &y,
                    train_idx,
                    &target,
                    m.training_latent(),
                )?;
            }
            reports.push(r);
            predictions.push(s.pred);
            keep_latent(&mut latents, m.as_ref());
        }
        (split, n, target)
    };
    let n_test = split.test.2.len();
    if let Some(dir) = &args.plots {
        let truth: Vec<Vec<f64>> = split
            .test
            .2
            .iter()
            .map(|&k| split.test.0.angles(k).to_vec())
            .collect();
        let names: Vec<String> = (0..truth.first().map_or(0, Vec::len))
            .map(|j| {
                ctx.config
                    .arm
                    .learned
                    .get(j)
                    .and_then(|&i| ctx.config.arm.joints.get(i))
                    .map_or(format!("j{j}"), |jc| jc.name.clone())
            })
            .collect();
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating plot folder {}", dir.display()))?;
        for (r, pred) in reports.iter().zip(&predictions) {
            plots::predicted_vs_truth(
                &dir.join(format!("pred_vs_truth_{}.png", r.name)),
                &r.name,
                &names,
                &truth,
                pred,
            )?;
        }
        plots::error_comparison(&dir.join("errors.png"), &reports, &names)?;
        if !latents.is_empty() {
            let clusters = kmeans(
                train_angles.as_slice(),
                train_angles.dim(),
                args.plot_clusters as usize,
                ctx.config.plan.kmeans_max_iterations,
                ctx.config.seeds.kmeans,
            )
            .assignment;
            for (name, x) in &latents {
                plots::latent_scatter(&dir.join(format!("latent_{name}.png")), name, x, &clusters)?;
            }
        }
    }
    if args.json {
        let out = EvalJson {
            methods: &reports,
            n_train,
            n_test,
            protocol: split.protocol.clone(),
        };
        println!("{}", serde_json::to_string(&out)?);
    } else {
        print_table(&reports, &split.protocol, n_train, n_test);
        println!("stages: {}", stages.summary());
    }
    Ok(())
}

fn print_table(reports: &[MethodReport], protocol: &str, n_train: usize, n_test: usize) {
    println!("protocol {protocol}");
    println!(
        "{n_train} training pairs, {n_test} test pairs; absolute errors in degrees over all test points and learned joints"
    );
    let joints = reports.first().map_or(0, |r| r.per_joint_mean_deg.len());
    let mut head = format!(
        "{:<8} {:>7} {:>7} {:>7} {:>7}",
        "method", "mean", "min", "max", "std"
    );
    for j in 0..joints {
        head.push_str(&format!(" {:>7}", format!("j{j}")));
    }
    head.push_str(&format!(
        " {:>6} {:>6} {:>8} {:>12} {:>10}",
        "in1σ", "in2σ", "fit s", "transform µs", "predict µs"
    ));
    println!("{head}");
    for r in reports {
        let mut line = format!(
            "{:<8} {:>7.3} {:>7.3} {:>7.3} {:>7.3}",
            r.name, r.mean_deg, r.min_deg, r.max_deg, r.std_deg
        );
        for v in &r.per_joint_mean_deg {
            line.push_str(&format!(" {v:>7.3}"));
        }
        let fit = r.fit_s.map_or("-".into(), |s| format!("{s:.2}"));
        line.push_str(&format!(
            " {:>5.1}% {:>5.1}% {:>8} {:>12.1} {:>10.1}",
            100.0 * r.coverage_1sigma,
            100.0 * r.coverage_2sigma,
            fit,
            r.transform_us_per_sample,
            r.predict_us_per_sample
        ));
        println!("{line}");
    }
}
