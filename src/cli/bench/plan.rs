//! `visroad bench plan`: roadmap planning on a model's training
//! configurations — the graph's build time, and p50/p95 of random queries
//! (seen-region checks, shortcutting and waypoint timing included) without
//! obstacles and with a visual obstacle. Queries go to goals in the seen
//! region (`plan.seen_radius_deg`): an unseen goal is refused at once, which
//! would time nothing. The obstacle is a box rendered by the simulator with the
//! model's cameras (`sim.obstacles` of the model's configuration, else a box
//! in the middle of the learned workspace), so the figure is meaningful for
//! models trained on simulated data.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::cli::Context;
use crate::cli::exit::BadInput;
use crate::cli::progress::bar;
use crate::cli::stats::p50_p95;
use visroad::bundle::{build_roadmap, load};
use visroad::config::GraphKind;
use visroad::dataset::synth::sample_free;
use visroad::plan::simulated::{WORKSPACE_BOX, obstacle_silhouettes};
use visroad::plan::{Obstacles, Planner, VisualInput, VisualObstacle};
use visroad::rig::crs::execution_model;

/// Random queries timed, per case.
const QUERIES: usize = 1000;
/// Builds timed; the median is reported.
const BUILDS: usize = 5;
/// Random free goals drawn per query kept before giving up on seen ones.
const DRAWS_PER_QUERY: usize = 100;

#[derive(Debug, Args)]
pub struct PlanBenchArgs {
    /// Trained model file (`visroad train --out`).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: PlanBenchArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let graph = cfg.plan.graph;
    let planning = load(&args.model)?;
    let mut build_ms = Vec::with_capacity(BUILDS);
    for _ in 0..BUILDS {
        let (_, stats) = build_roadmap(
            &planning.model_cfg,
            &planning.model.nodes,
            planning.model.neighbourhood.inputs(),
        )?;
        build_ms.push(
            stats.common_ms
                + match graph {
                    GraphKind::Knn => stats.knn_ms,
                    GraphKind::Report => stats.report_ms,
                },
        );
    }
    let (build_ms, _) = p50_p95(&mut build_ms);

    let rm = &planning.roadmap;
    let model = execution_model(cfg)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.dataset);
    let radius = cfg.plan.seen_radius_deg;
    let mut drawn = 0;
    let mut ends: Vec<[Vec<f64>; 2]> = Vec::with_capacity(QUERIES);
    while ends.len() < QUERIES && drawn < DRAWS_PER_QUERY * QUERIES {
        let (a, b) = (sample_free(cfg, &mut rng), sample_free(cfg, &mut rng));
        drawn += 1;
        if rm.seen(&b, radius).is_some() {
            ends.push([a, b]);
        }
    }
    if ends.len() < QUERIES {
        return Err(BadInput(format!(
            "only {} of {drawn} random free goals lie within plan.seen_radius_deg = {radius}° of a roadmap node; raise it for a model this small",
            ends.len()
        ))
        .into());
    }
    let open = Planner::new(rm, &cfg.arm, &cfg.plan, Obstacles::default(), model.clone())?;
    let pb = bar(2 * QUERIES as u64, "queries", ctx.quiet);
    let mut plain_ms = Vec::with_capacity(QUERIES);
    let mut failed = 0;
    for [a, b] in &ends {
        let t = Instant::now();
        let r = open.plan(a, b, graph);
        plain_ms.push(t.elapsed().as_secs_f64() * 1e3);
        failed += r.is_err() as usize;
        pb.inc(1);
    }

    let mcfg = &planning.model_cfg;
    let boxes = if mcfg.sim.obstacles.is_empty() {
        vec![WORKSPACE_BOX]
    } else {
        mcfg.sim.obstacles.clone()
    };
    let mut scene = mcfg.clone();
    scene.sim.obstacles.clear();
    let obstacle = VisualObstacle::new(
        obstacle_silhouettes(&scene, &boxes),
        cfg.plan.obstacle_margin_cells,
    );
    let visual = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: Some(VisualInput {
            obstacle: &obstacle,
            silhouettes: &planning.model.silhouettes,
        }),
    };
    let probe = Planner::new(rm, &cfg.arm, &cfg.plan, visual, model.clone())?;
    let blocked = probe.blocked_nodes().len();
    // Queries whose ends the obstacle does not block (others fail at once).
    let clear: Vec<&[Vec<f64>; 2]> = ends
        .iter()
        .filter(|[a, b]| probe.point_blocker(a).is_none() && probe.point_blocker(b).is_none())
        .collect();
    if clear.is_empty() {
        return Err(BadInput(format!(
            "the benchmark obstacle blocks the ends of all {QUERIES} random queries ({blocked} of {} nodes blocked)",
            rm.len()
        ))
        .into());
    }
    let mut obstacle_ms = Vec::with_capacity(QUERIES);
    let mut obstacle_failed = 0;
    for k in 0..QUERIES {
        let [a, b] = clear[k % clear.len()];
        // A new obstacle per query: blocking the nodes is part of the cost.
        let t = Instant::now();
        let r = Planner::new(rm, &cfg.arm, &cfg.plan, visual, model.clone())
            .and_then(|p| p.plan(a, b, graph));
        obstacle_ms.push(t.elapsed().as_secs_f64() * 1e3);
        obstacle_failed += r.is_err() as usize;
        pb.inc(1);
    }
    pb.finish_and_clear();
    let (q50, q95) = p50_p95(&mut plain_ms);
    let (o50, o95) = p50_p95(&mut obstacle_ms);
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "build_ms": build_ms,
                "query_ms_p50": q50,
                "query_ms_p95": q95,
                "query_obstacle_ms_p50": o50,
                "graph": graph.name(),
                "report_space": rm.report_space().name(),
            })
        );
    } else {
        println!(
            "{} roadmap of {} ({} nodes, {} kNN edges, {} clusters over {})",
            graph.name(),
            args.model.display(),
            rm.len(),
            rm.knn().edge_count(),
            rm.report().clusters(),
            rm.report_space().name()
        );
        println!("  build (median of {BUILDS})  {build_ms:.1} ms");
        println!("  goals drawn until {QUERIES} were seen (within {radius}° of a node): {drawn}");
        println!(
            "  {QUERIES} random queries  p50 {q50:.3} ms  p95 {q95:.3} ms  ({failed} without a plan)"
        );
        println!(
            "  with a visual obstacle ({blocked} nodes blocked; {} of the queries' ends clear, reused)  p50 {o50:.3} ms  p95 {o95:.3} ms  ({obstacle_failed} without a plan)",
            clear.len()
        );
    }
    Ok(())
}
