//! `visroad bench obstacles`: what the daemon's live obstacle update costs
//! per frame pair, with the model's stored silhouettes and the daemon's
//! functions: the foreground cells from the front end's downscaled fills
//! (estimator thread), the arm's silhouette at the pose, the unexplained
//! cells, the watch, and on a change the test of the remaining path
//! (control plane). The pairs follow the arm along a roadmap plan; their
//! foreground is the stored silhouettes of the node nearest each pose (the
//! arm as the cameras saw it) with, from the 30th pair on, a box rendered
//! by the simulator with the model's cameras (as `bench plan`'s obstacle).
//! Each pair is timed on the wall clock and on the thread's CPU clock: on
//! a shared machine the wall clock counts the time other processes ran.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use crate::cli::Context;
use crate::cli::exit::BadInput;
use crate::cli::stats::p50_p95;
use visroad::bundle::load;
use visroad::cpu_clock::thread_cpu_time;
use visroad::daemon::goal_input::{arm_at, blocked_on, plan_goal};
use visroad::plan::PackedMask;
use visroad::plan::live::{Change, LiveSettings, ObstacleWatch, foreground_cells, unexplained};
use visroad::plan::simulated::{WORKSPACE_BOX, obstacle_silhouettes};
use visroad::plan::validity::lerp_into;
use visroad::rig::crs::execution_model;

/// Frame pairs timed.
const PAIRS: usize = 600;
/// The pair from which the box is in view.
const BOX_FROM: usize = 30;
/// The camera frame period, ns (30 fps).
const PERIOD_NS: u64 = 33_333_333;

#[derive(Debug, Args)]
pub struct ObstacleBenchArgs {
    /// Trained model file (`visroad train --out`).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: ObstacleBenchArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let planning = load(&args.model)?;
    let sil = &planning.model.silhouettes;
    let rm = &planning.roadmap;
    if sil.len() != rm.len() || sil.is_empty() {
        return Err(BadInput(format!(
            "model {} stores no silhouette per roadmap node: live obstacles cannot be tested with it",
            args.model.display()
        ))
        .into());
    }
    let exec = execution_model(cfg)?;
    // A long plan: from the first node to the farthest one it can reach.
    let first = rm.node(0).to_vec();
    let plan = (1..rm.len() as u32)
        .rev()
        .map(|i| rm.node(i).to_vec())
        .filter(|q| rm.distance(q, &first) > 60.0)
        .find_map(|q| plan_goal(cfg, &planning, &exec, &first, &q, None).ok())
        .ok_or_else(|| BadInput("no plan of 60° or more between roadmap nodes".into()))?;
    let mut path = vec![first];
    path.extend(plan.waypoints.iter().map(|w| w.joints_deg.clone()));

    let mut scene = planning.model_cfg.clone();
    let boxes = if scene.sim.obstacles.is_empty() {
        vec![WORKSPACE_BOX]
    } else {
        std::mem::take(&mut scene.sim.obstacles)
    };
    scene.sim.obstacles.clear();
    let seen_box = obstacle_silhouettes(&scene, &boxes);
    let (w, h) = (sil.width, sil.height);

    let mut watch = ObstacleWatch::new(LiveSettings::from_config(cfg));
    let mut all_ms = Vec::with_capacity(PAIRS);
    let mut changed_ms = Vec::new();
    let mut cpu_ms = Vec::with_capacity(PAIRS);
    let mut changed_cpu_ms = Vec::new();
    let mut q = vec![0.0; rm.dim()];
    let mut blocked_pairs = 0;
    for k in 0..PAIRS {
        // The pose along the path, there and back.
        let s = (k % 200) as f64 / 199.0;
        let s = if (k / 200) % 2 == 0 { s } else { 1.0 - s };
        let f = s * (path.len() - 1) as f64;
        let i = (f.floor() as usize).min(path.len() - 2);
        lerp_into(&path[i], &path[i + 1], f - i as f64, &mut q);
        let node = rm.nearest_node(&q) as usize;
        // What the front end hands over: fill fractions per cell.
        let fills: [Vec<f32>; 2] = [0, 1].map(|c| {
            let arm = PackedMask::from_words(w, h, sil.image(node, c).to_vec()).expect("stored");
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let on = arm.get(x, y) || (k >= BOX_FROM && seen_box[c].get(x, y));
                    if on { 1.0 } else { 0.0 }
                })
                .collect()
        });
        let t = Instant::now();
        let c0 = thread_cpu_time();
        let fg = foreground_cells([&fills[0], &fills[1]], w, h, cfg.learn.silhouette_min_fill);
        let arm = arm_at(cfg, &planning, &q).expect("checked above");
        let change = watch.observe(k as u64 * PERIOD_NS, unexplained(&fg, &arm));
        let checked = change == Change::Changed;
        if checked && let Some(o) = watch.obstacle() {
            let mut rest = vec![q.clone()];
            rest.extend(path[i + 1..].iter().cloned());
            blocked_pairs += blocked_on(cfg, &planning, o, &rest).is_some() as usize;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let cpu = (thread_cpu_time() - c0).as_secs_f64() * 1e3;
        all_ms.push(ms);
        cpu_ms.push(cpu);
        if checked {
            changed_ms.push(ms);
            changed_cpu_ms.push(cpu);
        }
    }
    let max_ms = all_ms.iter().copied().fold(0.0, f64::max);
    let (p50, p95) = p50_p95(&mut all_ms);
    let changes = changed_ms.len();
    let (c50, c95) = p50_p95(&mut changed_ms);
    let cpu_max = cpu_ms.iter().copied().fold(0.0, f64::max);
    let (u50, u95) = p50_p95(&mut cpu_ms);
    let (cc50, cc95) = p50_p95(&mut changed_cpu_ms);
    let cells = watch.held_cells();
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "obstacle_update_ms_p50": p50,
                "obstacle_update_ms_p95": p95,
                "obstacle_update_ms_max": max_ms,
                "obstacle_changed_ms_p50": c50,
                "obstacle_changed_ms_p95": c95,
                "obstacle_update_cpu_ms_p50": u50,
                "obstacle_update_cpu_ms_p95": u95,
                "obstacle_update_cpu_ms_max": cpu_max,
                "obstacle_changed_cpu_ms_p50": cc50,
                "obstacle_changed_cpu_ms_p95": cc95,
                "changes": changes,
                "pairs": PAIRS,
                "nodes": rm.len(),
                "held_cells": cells,
            })
        );
    } else {
        println!(
            "live obstacle update, {PAIRS} pairs along a {:.0}° plan of {} ({} nodes)",
            plan.length_deg,
            args.model.display(),
            rm.len()
        );
        println!("  per pair  p50 {p50:.3} ms  p95 {p95:.3} ms  max {max_ms:.3} ms (wall)");
        println!("            p50 {u50:.3} ms  p95 {u95:.3} ms  max {cpu_max:.3} ms (thread CPU)");
        println!(
            "  pairs that changed the obstacle ({changes}, the path tested; {blocked_pairs} found it blocked)  p50 {c50:.3} ms  p95 {c95:.3} ms (wall), p50 {cc50:.3} ms  p95 {cc95:.3} ms (CPU)"
        );
        println!("  held at the end: {} and {} cells", cells[0], cells[1]);
    }
    Ok(())
}
