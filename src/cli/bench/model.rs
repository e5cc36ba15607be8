//! `visroad bench model`: how long loading a model file takes (read,
//! checksum, decode), and the per-sample cost of its online path (basis
//! projection, reducer transform, GP prediction, and the goal acceptance
//! rule's checks against the stored training inputs).

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use crate::cli::Context;
use crate::cli::stats::p50_p95;
use visroad::learn::gating::Rule;
use visroad::learn::{Method, Model};

#[derive(Debug, Args)]
pub struct ModelBenchArgs {
    /// Model file to load.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Loads to time.
    #[arg(long, default_value_t = 10)]
    loads: usize,
    /// Samples to time the online path on.
    #[arg(long, default_value_t = 200)]
    samples: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: ModelBenchArgs) -> anyhow::Result<()> {
    let mut load_ms = Vec::new();
    let mut model = None;
    for _ in 0..args.loads.max(1) {
        let t = Instant::now();
        let m = Model::load(&args.model)?;
        load_ms.push(t.elapsed().as_secs_f64() * 1e3);
        model = Some(m);
    }
    let model = model.expect("at least one load");
    let size = std::fs::metadata(&args.model)?.len();
    // Inputs near the training distribution: the basis mean plus a component
    // direction of varying size (any input costs the same).
    let d = model.basis.input_dim();
    let rule = Rule::from_config(&ctx.config);
    let (mut project_us, mut transform_us, mut predict_us) = (Vec::new(), Vec::new(), Vec::new());
    let mut gating_us = Vec::new();
    for s in 0..args.samples.max(1) {
        let c = s % model.basis.dim().max(1);
        let scale = (model.basis.variances.get(c).copied().unwrap_or(1.0)).sqrt() as f32
            * ((s % 7) as f32 / 3.0 - 1.0);
        let y: Vec<f32> = (0..d)
            .map(|i| model.basis.mean[i] + scale * model.basis.components[c * d + i])
            .collect();
        let t0 = Instant::now();
        let z = model
            .basis
            .project_first(&y, model.pipeline.inputs_used())?;
        let t1 = Instant::now();
        let x = model.pipeline.transform(&z)?;
        let t2 = Instant::now();
        let p = model.pipeline.predict_latent(&x)?;
        let t3 = Instant::now();
        let checks = model
            .neighbourhood
            .checks(rule.neighbours, &z, &p.mean, &p.sigma);
        std::hint::black_box(rule.decide(&checks));
        gating_us.push(t3.elapsed().as_secs_f64() * 1e6);
        project_us.push((t1 - t0).as_secs_f64() * 1e6);
        transform_us.push((t2 - t1).as_secs_f64() * 1e6);
        predict_us.push((t3 - t2).as_secs_f64() * 1e6);
    }
    let (l50, l95) = p50_p95(&mut load_ms);
    let (p50, _) = p50_p95(&mut project_us);
    let (t50, _) = p50_p95(&mut transform_us);
    let (g50, g95) = p50_p95(&mut predict_us);
    let (c50, c95) = p50_p95(&mut gating_us);
    let name = model.pipeline.name();
    if args.json {
        println!(
            "{{\"model\":\"{}\",\"bytes\":{size},\"method\":\"{name}\",\"nodes\":{},\"load_ms\":{l50:.2},\"load_ms_p95\":{l95:.2},\"project_us_p50\":{p50:.1},\"transform_us_p50\":{t50:.1},\"predict_us_p50\":{g50:.1},\"predict_us_p95\":{g95:.1},\"gating_us_p50\":{c50:.1},\"gating_us_p95\":{c95:.1}}}",
            args.model
                .display()
                .to_string()
                .replace('\\', "\\\\")
                .replace('"', "\\\""),
            model.nodes.len()
        );
    } else {
        println!(
            "model {} ({:.1} MB, {name}, {} nodes)",
            args.model.display(),
            size as f64 / 1e6,
            model.nodes.len()
        );
        println!(
            "  load (read + checksum + decode)  p50 {l50:.1} ms  p95 {l95:.1} ms  ({} loads)",
            load_ms.len()
        );
        println!(
            "  per sample p50: basis projection {p50:.1} µs, transform {t50:.1} µs, GP predict {g50:.1} µs (p95 {g95:.1} µs)"
        );
        println!(
            "  goal acceptance checks ({} nearest of {} training inputs)  p50 {c50:.1} µs  p95 {c95:.1} µs",
            rule.neighbours,
            model.neighbourhood.inputs().len()
        );
    }
    Ok(())
}
