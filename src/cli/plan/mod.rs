//! `visroad plan`: a path through a model's roadmap from a start to a goal
//! (joint angles, estimated from frame pairs, or test points of the model's
//! split), around obstacles seen by the cameras and the configured keep-out
//! boxes, as timed waypoints.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::{ArgGroup, Args};

pub mod obstacles;

use crate::cli::estimate::estimate_pair;
use crate::cli::exit::BadInput;
use crate::cli::{Angles, Context};
use obstacles::{obstacle_from_images, obstacle_from_masks};
use visroad::bundle::{Planning, load};
use visroad::config::GraphKind;
use visroad::dataset::Dataset;
use visroad::experiment::model_test_pairs;
use visroad::plan::plots::{filmstrip, obstacle as obstacle_png, roadmap_3d};
use visroad::plan::simulated::predict_rendered;
use visroad::plan::{Obstacles, PathMetrics, Plan, Planner, VisualInput, VisualObstacle};
use visroad::rig::crs::execution_model;

/// Silhouettes in the filmstrip.
const FILMSTRIP_FRAMES: usize = 10;

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("start").required(true).args(["from_joints", "from_images", "from_test"])))]
#[command(group(ArgGroup::new("goal").required(true).args(["to_joints", "to_images", "to_test"])))]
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
    /// Start: test point K (from 0) of the model's held-out split of
    /// --dataset, estimated by the model from its frames: the pairs and the
    /// order of `visroad eval --model`.
    #[arg(long, value_name = "K", requires = "dataset")]
    from_test: Option<usize>,
    /// Goal: learned joint angles in degrees, comma-separated.
    #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
    to_joints: Option<Angles>,
    /// Goal: estimated by the model from a frame pair (camera 0, camera 1).
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    to_images: Option<Vec<PathBuf>>,
    /// Goal: test point L (from 0) of the model's held-out split of --dataset.
    #[arg(long, value_name = "L", requires = "dataset")]
    to_test: Option<usize>,
    /// The labelled dataset the model was trained on, whose test points
    /// --from-test and --to-test pick.
    #[arg(long, value_name = "DIR")]
    dataset: Option<PathBuf>,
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

/// One end of the plan as the command line gives it.
enum End<'a> {
    Joints(&'a Angles),
    Images(&'a [PathBuf]),
    Test(usize),
}

impl<'a> End<'a> {
    fn of(
        joints: &'a Option<Angles>,
        images: &'a Option<Vec<PathBuf>>,
        test: Option<usize>,
    ) -> Self {
        match (joints, images, test) {
            (Some(a), _, _) => End::Joints(a),
            (None, Some(p), _) => End::Images(p),
            (None, None, Some(k)) => End::Test(k),
            (None, None, None) => unreachable!("clap requires one of the group"),
        }
    }
}

/// The model's test points in the dataset it was trained on.
struct TestPoints {
    dataset: Dataset,
    pairs: Vec<usize>,
}

impl TestPoints {
    fn open(planning: &Planning, dir: &Path) -> anyhow::Result<Self> {
        let dataset = Dataset::open(dir, &planning.model_cfg)
            .with_context(|| format!("--dataset {}", dir.display()))?;
        let pairs = model_test_pairs(&planning.model_cfg, &dataset, &planning.model.nodes)
            .context("--dataset")?;
        Ok(Self { dataset, pairs })
    }

    /// The frame files of test point `k`, or an error naming `flag`.
    fn frames(&self, k: usize, flag: &str) -> Result<[PathBuf; 2], BadInput> {
        let Some(&pair) = self.pairs.get(k) else {
            return Err(BadInput(format!(
                "{flag} {k}: the model's test split of {} has {} test points (0 to {})",
                self.dataset.root().display(),
                self.pairs.len(),
                self.pairs.len().saturating_sub(1)
            )));
        };
        Ok([0, 1].map(|cam| self.dataset.frame_file(cam, pair)))
    }
}

/// An end's angles: as given, or estimated from a frame pair (given, or
/// test point `k`'s). `flag` names the option in errors and the log.
fn end(
    planning: &Planning,
    model_path: &Path,
    tests: Option<&TestPoints>,
    which: End,
    flag: &str,
) -> anyhow::Result<Vec<f64>> {
    let paths = match which {
        End::Joints(a) => return Ok(a.0.clone()),
        End::Images(p) => [p[0].clone(), p[1].clone()],
        End::Test(k) => {
            let tests = tests.expect("opened when a test point is asked for");
            let frames = tests.frames(k, flag)?;
            let truth = tests.dataset.angles(tests.pairs[k]);
            tracing::info!(
                "{flag} {k}: pair {} of the dataset, true {truth:.2?} deg",
                tests.pairs[k]
            );
            frames
        }
    };
    let p = estimate_pair(
        &planning.model,
        &planning.model_cfg,
        model_path,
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
    let tests = match (&args.dataset, args.from_test.or(args.to_test)) {
        (Some(dir), Some(_)) => Some(TestPoints::open(&planning, dir)?),
        _ => None,
    };
    let (start_flag, goal_flag) = (
        if args.from_test.is_some() {
            "--from-test"
        } else {
            "--from-images"
        },
        if args.to_test.is_some() {
            "--to-test"
        } else {
            "--to-images"
        },
    );
    let start = end(
        &planning,
        &args.model,
        tests.as_ref(),
        End::of(&args.from_joints, &args.from_images, args.from_test),
        start_flag,
    )?;
    let goal = end(
        &planning,
        &args.model,
        tests.as_ref(),
        End::of(&args.to_joints, &args.to_images, args.to_test),
        goal_flag,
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
