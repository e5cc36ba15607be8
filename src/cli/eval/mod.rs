//! `visroad eval`: the report's Table 3.1. Each method is fitted on the
//! training part and scored on the test part: protocol (a) a seeded random
//! split of one dataset; protocol (b) all of one dataset for training and an
//! independent dataset for testing (`--test-dataset`); `--validation` scores
//! on a split of the training part instead (for tuning, never the test set),
//! of random pairs or of whole trajectory segments.

mod points;

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;
use serde::Serialize;

use crate::cli::Context;
use visroad::experiment::gating::Gating;
use visroad::experiment::task_space::TipErrors;
use visroad::experiment::{Evaluation, Fit, HeldOut, MethodResult, Request, Validation, evaluate};
use visroad::learn::features::Source;
use visroad::learn::metrics::MethodReport;
use visroad::learn::plots;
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
    /// Judge every test estimate by the daemon's acceptance rule (σ,
    /// nearest-training-pair agreement, novelty: daemon.max_goal_sigma_deg,
    /// goal_neighbours, max_goal_spread_deg, max_goal_novelty) and report
    /// per method how many wrong estimates it refuses and good ones it loses.
    #[arg(long)]
    gating: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Write PNG plots into this folder: predicted vs true per joint, error
    /// comparison, and per method with a latent space a 3-D scatter of its
    /// training embedding's first three dimensions coloured by k-means
    /// cluster of the training angles; with --gating the refusal curve
    /// (gating.png: worst accepted error against the share refused as the
    /// acceptance rule's limits are scaled).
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

/// A method's figures: the report's, the tool tip's, the gating's.
#[derive(Serialize)]
struct MethodJson<'a> {
    #[serde(flatten)]
    report: &'a MethodReport,
    #[serde(flatten)]
    tip: &'a TipErrors,
    #[serde(skip_serializing_if = "Option::is_none")]
    gating: Option<&'a Gating>,
    #[serde(skip_serializing_if = "Option::is_none")]
    calibration: Option<&'a HeldOut>,
}

#[derive(Serialize)]
struct EvalJson<'a> {
    methods: Vec<MethodJson<'a>>,
    n_train: usize,
    n_test: usize,
    protocol: &'a str,
}

pub fn run(ctx: &Context, args: EvalArgs) -> anyhow::Result<()> {
    let validation = match (args.validation, args.validation_segments) {
        (false, _) => None,
        (true, false) => Some(Validation::RandomPairs),
        (true, true) => Some(Validation::Segments),
    };
    let req = Request {
        dataset: &args.dataset,
        test_dataset: args.test_dataset.as_deref(),
        validation,
        source: if args.masks {
            Source::Masks
        } else {
            Source::Frames
        },
        fit: match &args.model {
            Some(path) => Fit::Model(path.clone()),
            None => Fit::Compare(args.compare.clone()),
        },
        gating: args.gating,
    };
    let talk = !ctx.quiet && !args.json;
    let ev = evaluate(&ctx.config, &req, &mut |r| {
        if talk && let Some(fit_s) = r.fit_s {
            eprintln!("{}: mean {:.3}° (fit {fit_s:.1} s)", r.name, r.mean_deg);
        }
    })?;
    if let (Some(dir), Some(y)) = (&args.points, &ev.train_inputs) {
        for m in &ev.methods {
            points::write(
                dir,
                &m.report.name,
                &m.scored,
                &ev.split.test.pairs,
                y,
                &ev.split.train.pairs,
                &ev.train_angles,
                m.training_latent.as_ref(),
            )?;
        }
    }
    if let Some(dir) = &args.plots {
        write_plots(ctx, &ev, dir, args.plot_clusters as usize)?;
    }
    let n_test = ev.split.test.pairs.len();
    if args.json {
        let methods = ev
            .methods
            .iter()
            .map(|m| MethodJson {
                report: &m.report,
                tip: &m.tip,
                gating: m.gating.as_ref(),
                calibration: m.calibration.as_ref(),
            })
            .collect();
        let out = EvalJson {
            methods,
            n_train: ev.n_train,
            n_test,
            protocol: &ev.split.protocol,
        };
        println!("{}", serde_json::to_string(&out)?);
    } else {
        print_table(&ev.methods, &ev.split.protocol, ev.n_train, n_test);
        print_calibration(&ev.methods);
        if args.gating {
            print_gating(&ev.methods);
        }
        println!("stages: {}", ev.stages.summary());
    }
    Ok(())
}

/// Test points drawn in the close view of predicted against true angles
/// (the report's figures show 100).
const CLOSE_VIEW: usize = 100;

/// Predicted against true angles per method (all test points, and the
/// first 100 as the report shows them), the error comparison, and the
/// training angles and embeddings coloured by k-means cluster of the
/// training angles.
fn write_plots(ctx: &Context, ev: &Evaluation, dir: &Path, clusters: usize) -> anyhow::Result<()> {
    let truth = &ev.methods.first().map_or(&[][..], |m| &m.scored.truth[..]);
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
    for m in &ev.methods {
        let name = &m.report.name;
        let (pred, sigma) = (&m.scored.pred, &m.scored.sigma);
        let all = format!("all {} test points", truth.len());
        plots::predicted_vs_truth(
            &dir.join(format!("pred_vs_truth_{name}.png")),
            name,
            &all,
            &names,
            truth,
            pred,
            sigma,
        )?;
        if truth.len() > CLOSE_VIEW {
            let n = CLOSE_VIEW;
            plots::predicted_vs_truth(
                &dir.join(format!("pred_vs_truth_{name}_{n}.png")),
                name,
                &format!("the first {n} test points"),
                &names,
                &truth[..n],
                &pred[..n],
                &sigma[..n.min(sigma.len())],
            )?;
        }
    }
    let spreads: Vec<plots::ErrorSpread> = ev
        .methods
        .iter()
        .map(|m| plots::ErrorSpread::of(&m.report.name, truth, &m.scored.pred))
        .collect();
    plots::error_comparison(&dir.join("errors.png"), &spreads, &names)?;
    let curves: Vec<plots::RefusalCurve> = ev
        .methods
        .iter()
        .filter_map(|m| {
            let g = m.gating.as_ref()?;
            Some(plots::RefusalCurve {
                method: m.report.name.clone(),
                points: g
                    .curve
                    .iter()
                    .map(|p| (p.refused, p.worst_accepted_deg))
                    .collect(),
                default: (
                    1.0 - g.accepted as f64 / g.pairs.max(1) as f64,
                    g.accepted_max_deg,
                ),
            })
        })
        .collect();
    if !curves.is_empty() {
        plots::refusal_curve(&dir.join("gating.png"), &curves)?;
    }
    if !ev.train_angles.is_empty() {
        let assignment = kmeans(
            ev.train_angles.as_slice(),
            ev.train_angles.dim(),
            clusters,
            ctx.config.plan.kmeans_max_iterations,
            ctx.config.seeds.kmeans,
        )
        .assignment;
        let joint = |j: usize| names.get(j).map_or("-", String::as_str);
        plots::cluster_scatter(
            &dir.join("train_angles_kmeans.png"),
            &format!("training angles (deg), colour = k-means cluster ({clusters})"),
            [joint(0), joint(1), joint(2)],
            &ev.train_angles,
            &assignment,
        )?;
        for m in &ev.methods {
            if let Some(x) = &m.training_latent {
                let name = &m.report.name;
                plots::cluster_scatter(
                    &dir.join(format!("latent_{name}.png")),
                    &format!(
                        "{name}: latent dimensions 1-3, colour = k-means cluster of the angles"
                    ),
                    ["latent 1", "latent 2", "latent 3"],
                    x,
                    &assignment,
                )?;
            }
        }
    }
    Ok(())
}

fn print_table(methods: &[MethodResult], protocol: &str, n_train: usize, n_test: usize) {
    println!("protocol {protocol}");
    println!(
        "{n_train} training pairs, {n_test} test pairs; absolute errors in degrees over all test points and learned joints"
    );
    let joints = methods
        .first()
        .map_or(0, |m| m.report.per_joint_mean_deg.len());
    let mut head = format!(
        "{:<8} {:>7} {:>7} {:>7} {:>7}",
        "method", "mean", "min", "max", "std"
    );
    for j in 0..joints {
        head.push_str(&format!(" {:>7}", format!("j{j}")));
    }
    head.push_str(&format!(
        " {:>6} {:>6} {:>8} {:>8} {:>8} {:>12} {:>10}",
        "in1σ", "in2σ", "tip mm", "tip p95", "fit s", "transform µs", "predict µs"
    ));
    println!("{head}");
    for m in methods {
        let r = &m.report;
        let mut line = format!(
            "{:<8} {:>7.3} {:>7.3} {:>7.3} {:>7.3}",
            r.name, r.mean_deg, r.min_deg, r.max_deg, r.std_deg
        );
        for v in &r.per_joint_mean_deg {
            line.push_str(&format!(" {v:>7.3}"));
        }
        let fit = r.fit_s.map_or("-".into(), |s| format!("{s:.2}"));
        line.push_str(&format!(
            " {:>5.1}% {:>5.1}% {:>8.1} {:>8.1} {:>8} {:>12.1} {:>10.1}",
            100.0 * r.coverage_1sigma,
            100.0 * r.coverage_2sigma,
            m.tip.tip_mm_mean,
            m.tip.tip_mm_p95,
            fit,
            r.transform_us_per_sample,
            r.predict_us_per_sample
        ));
        println!("{line}");
    }
}

fn print_calibration(methods: &[MethodResult]) {
    for m in methods {
        let (Some(h), r) = (&m.calibration, &m.report) else {
            continue;
        };
        let per_joint: Vec<String> = h
            .calibration
            .joints()
            .iter()
            .map(|j| format!("σ × {:.2}, 95.4 % at ± {:.2} σ'", j.scale, j.wide))
            .collect();
        let pct = |c: [f64; 2]| format!("{:.1} / {:.1} %", 100.0 * c[0], 100.0 * c[1]);
        println!(
            "{}: σ calibrated on {} held-out training pairs ({}): in σ / 2σ there {} → in σ' / 95.4 % interval {}; on the test pairs {} → {}",
            r.name,
            h.held_out_pairs,
            per_joint.join(", "),
            pct(h.coverage_before),
            pct(h.coverage_after),
            pct([
                r.raw_coverage_1sigma.unwrap_or(r.coverage_1sigma),
                r.raw_coverage_2sigma.unwrap_or(r.coverage_2sigma)
            ]),
            pct([r.coverage_1sigma, r.coverage_2sigma]),
        );
    }
}

fn print_gating(methods: &[MethodResult]) {
    println!(
        "gating (daemon's acceptance rule): refused of err>5°, refused of err<1°, accepted with err>5° / accepted, worst accepted, tip p95 of accepted; refusals uncertain/unseen/ambiguous"
    );
    for m in methods {
        if let Some(g) = &m.gating {
            println!(
                "{:<12} {:>6.1}% {:>6.1}% {:>5} / {:<5} {:>7.2}° {:>8.1} mm   {}/{}/{}",
                m.report.name,
                100.0 * g.refused_of_err_gt5,
                100.0 * g.refused_of_err_lt1,
                g.accepted_err_gt5,
                g.accepted,
                g.accepted_max_deg,
                g.tip_mm_p95,
                g.uncertain,
                g.unseen,
                g.ambiguous
            );
        }
    }
}
