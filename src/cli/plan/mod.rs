//! `visroad plan`: a path through a model's roadmap from a start to a goal
//! (joint angles, or estimated from frame pairs), around obstacles seen by
//! the cameras and the configured keep-out boxes, as timed waypoints.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{ArgGroup, Args};

pub mod obstacles;

use crate::cli::estimate::estimate_pair;
use crate::cli::{Angles, Context};
use obstacles::{obstacle_from_images, obstacle_from_masks};
use visroad::bundle::{Planning, load};
use visroad::config::GraphKind;
use visroad::plan::plots::{filmstrip, obstacle as obstacle_png, roadmap_3d};
use visroad::plan::simulated::predict_rendered;
use visroad::plan::{Obstacles, PathMetrics, Plan, Planner, VisualInput, VisualObstacle};
use visroad::rig::crs::execution_model;

/// Silhouettes in the filmstrip.
const FILMSTRIP_FRAMES: usize = 10;

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("start").required(true).args(["from_joints", "from_images"])))]
#[command(group(ArgGroup::new("goal").required(true).args(["to_joints", "to_images"])))]
#[command(
    after_help = "The front end (for --*-images) runs with the configuration stored in \
the model; limits, [plan] (keep-out boxes, margin, waypoint step) and the CRS speed come from \
--config (default: the embedded one)."
)]
pub struct PlanArgs {
    /// Trained model file (`visroad train --out`), holding the roadmap.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Start: learned joint angles in degrees, comma-separated.
    #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
    from_joints: Option<Angles>,
    /// Start: estimated by the model from a frame pair (camera 0, camera 1).
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    from_images: Option<Vec<PathBuf>>,
    /// Goal: learned joint angles in degrees, comma-separated.
    #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
    to_joints: Option<Angles>,
    /// Goal: estimated by the model from a frame pair (camera 0, camera 1).
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    to_images: Option<Vec<PathBuf>>,
    /// Obstacle silhouettes (PNG, non-zero = obstacle) of camera 0 and 1, at
    /// the camera size or the downscaled size.
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"], conflicts_with = "obstacle_images")]
    obstacle_masks: Option<Vec<PathBuf>>,
    /// Frames (camera 0, camera 1) of the scene with the obstacle in view
    /// and the arm anywhere: the obstacle is their foreground less the arm's
    /// silhouette at its estimated configuration.
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    obstacle_images: Option<Vec<PathBuf>>,
    /// Roadmap to search [default: plan.graph].
    #[arg(long, value_enum)]
    graph: Option<GraphKind>,
    /// Take a goal outside the seen region (farther than
    /// plan.seen_radius_deg from every roadmap node) instead of refusing it.
    #[arg(long)]
    allow_unseen: bool,
    /// Also report the model's largest σ along the path (max_sigma_deg):
    /// each waypoint rendered in the model's simulated scene and estimated
    /// (meaningful for models trained on simulated data).
    #[arg(long)]
    sigma: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Write roadmap.png (roadmap and path in joint space), filmstrip.png
    /// (silhouettes along the path) and obstacle.png (the dilated obstacle
    /// silhouettes, written even when no plan is found) into this folder.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

/// An end given as angles or estimated from a frame pair.
fn end(
    planning: &Planning,
    args: &PlanArgs,
    joints: &Option<Angles>,
    images: &Option<Vec<PathBuf>>,
    flag: &str,
) -> anyhow::Result<Vec<f64>> {
    if let Some(a) = joints {
        return Ok(a.0.clone());
    }
    let paths = images.as_ref().expect("clap requires one of the pair");
    let p = estimate_pair(
        &planning.model,
        &planning.model_cfg,
        &args.model,
        [&paths[0], &paths[1]],
    )
    .context(flag.to_string())?;
    let pm: Vec<String> = p
        .mean
        .iter()
        .zip(&p.sigma)
        .map(|(m, s)| format!("{m:.2}±{s:.2}"))
        .collect();
    tracing::info!("{flag}: estimated {} deg", pm.join(", "));
    Ok(p.mean)
}

pub fn run(ctx: &Context, args: PlanArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let planning = load(&args.model)?;
    let start = end(
        &planning,
        &args,
        &args.from_joints,
        &args.from_images,
        "--from-images",
    )?;
    let goal = end(
        &planning,
        &args,
        &args.to_joints,
        &args.to_images,
        "--to-images",
    )?;
    let margin = cfg.plan.obstacle_margin_cells;
    let obstacle: Option<VisualObstacle> = match (&args.obstacle_masks, &args.obstacle_images) {
        (Some(paths), _) => Some(obstacle_from_masks(&planning.model_cfg, margin, paths)?),
        (None, Some(paths)) => Some(obstacle_from_images(&planning, margin, &args.model, paths)?),
        (None, None) => None,
    };
    let obstacles = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: obstacle.as_ref().map(|o| VisualInput {
            obstacle: o,
            silhouettes: &planning.model.silhouettes,
        }),
    };
    if let (Some(dir), Some(o)) = (&args.plots, &obstacle) {
        // Before planning, so a refused plan still shows what blocked it.
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        obstacle_png(&dir.join("obstacle.png"), o)?;
    }
    let graph = args.graph.unwrap_or(cfg.plan.graph);
    let planner = Planner::new(
        &planning.roadmap,
        &cfg.arm,
        &cfg.plan,
        obstacles,
        execution_model(cfg)?,
    )?
    .allow_unseen_goal(args.allow_unseen);
    let plan = planner.plan(&start, &goal, graph)?;
    let metrics = planner.metrics(&plan);
    let max_sigma = if args.sigma {
        Some(max_sigma_deg(&planning, &start, &plan)?)
    } else {
        None
    };
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let names = joint_names(ctx);
        let blocked: Vec<u32> = planner.blocked_nodes().iter().map(|&(i, _)| i).collect();
        roadmap_3d(
            &dir.join("roadmap.png"),
            &planning.roadmap,
            &blocked,
            &plan,
            &names,
        )?;
        filmstrip(
            &dir.join("filmstrip.png"),
            &planning.roadmap,
            &planning.model.silhouettes,
            obstacle.as_ref(),
            &start,
            &plan,
            FILMSTRIP_FRAMES,
        )?;
    }
    if args.json {
        println!("{}", json(&plan, &metrics, max_sigma));
    } else {
        print_plan(ctx, &plan, planner.blocked_nodes().len());
        print_metrics(&metrics, max_sigma, planner.seen().radius_deg());
        if let Some(dir) = &args.plots {
            println!("plots in {}", dir.display());
        }
    }
    Ok(())
}

fn joint_names(ctx: &Context) -> Vec<String> {
    ctx.config
        .arm
        .learned_joints()
        .map(|j| j.name.clone())
        .collect()
}

/// The largest σ of any learned joint over the start and the waypoints,
/// each rendered in the model's scene and estimated by the model.
fn max_sigma_deg(planning: &Planning, start: &[f64], plan: &Plan) -> anyhow::Result<f64> {
    let mut configs = vec![start.to_vec()];
    configs.extend(plan.waypoints.iter().map(|w| w.joints_deg.clone()));
    let predictions = predict_rendered(&planning.model_cfg, &planning.model, &configs)
        .context("--sigma: estimating the rendered waypoints")?;
    Ok(predictions
        .iter()
        .flat_map(|p| p.sigma.iter().copied())
        .fold(0.0, f64::max))
}

fn print_metrics(m: &PathMetrics, max_sigma: Option<f64>, radius_deg: f64) {
    println!(
        "straight move {:.2} deg; farthest sample {:.2} deg from a roadmap node (seen radius {radius_deg} deg){}",
        m.straight_deg,
        m.max_node_distance_deg,
        max_sigma.map_or(String::new(), |s| format!(
            "; largest model σ along the path {s:.2} deg"
        ))
    );
}

fn json(plan: &Plan, metrics: &PathMetrics, max_sigma: Option<f64>) -> serde_json::Value {
    let waypoints: Vec<&[f64]> = plan
        .waypoints
        .iter()
        .map(|w| w.joints_deg.as_slice())
        .collect();
    serde_json::json!({
        "nodes": plan.nodes,
        "waypoints": waypoints,
        "length_deg": plan.length_deg,
        "straight_deg": metrics.straight_deg,
        "max_node_distance_deg": metrics.max_node_distance_deg,
        "max_sigma_deg": max_sigma,
        "duration_s": plan.duration_s,
        "graph": plan.graph.name(),
    })
}

fn angles(q: &[f64]) -> String {
    q.iter()
        .map(|a| format!("{a:8.2}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn print_plan(ctx: &Context, plan: &Plan, blocked: usize) {
    let names = joint_names(ctx);
    println!(
        "{} roadmap: {} nodes searched{}",
        plan.graph.name(),
        plan.nodes.len(),
        if blocked > 0 {
            format!(", {blocked} blocked by obstacles")
        } else {
            String::new()
        }
    );
    println!("nodes: {:?}", plan.nodes);
    println!(
        "path after shortcutting ({} vertices), deg: {}",
        plan.path.len(),
        names.join(", ")
    );
    for (k, q) in plan.path.iter().enumerate() {
        let what = match k {
            0 => "start",
            _ if k + 1 == plan.path.len() => "goal",
            _ => "via",
        };
        println!("  {what:>5} {}", angles(q));
    }
    println!(
        "length {:.2} deg in joint space, {} waypoints, {:.2} s at SPEED {} (stop-and-go)",
        plan.length_deg,
        plan.waypoints.len(),
        plan.duration_s,
        ctx.config.crs.speed_percent
    );
}
