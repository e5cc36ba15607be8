//! `visroad daemon --dry-run`: the whole pipeline on a recording. Frame
//! pairs are estimated as fast as they can be read, in recorded order;
//! goals from a CSV fire when recorded time passes their `t_s`; each is
//! planned from the simulated controller's position (on a pty, paced at the
//! baud rate) and streamed to it. The recorded arm does not follow the
//! commands, so divergence is logged, never acted on: each estimate while a
//! plan is under way is compared with where the plan's timing puts the
//! commanded arm at that recorded instant.
//!
//! The log is JSON lines of estimates, goals, plans, waypoints reached and
//! the command lines the controller received. It holds nothing taken from
//! the wall clock, and the position polls are left out (how many a move
//! takes depends on the machine's timing), so the same recording, model
//! and goals give a byte-identical log.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde_json::json;
use visroad_camera::pairing::PairedSources;
use visroad_camera::{FrameSource, Picture};
use visroad_crs::{Arm, Progress, Waypoint};
use visroad_ipc::ValidGoal;

use super::estimator::Estimator;
use super::goal_input::{GoalAngles, goal_angles, plan_goal};
use super::rig::sim_arm;
use crate::cli::exit::BadInput;
use crate::cli::plan_setup::{Planning, execution_model};
use crate::config::Config;
use crate::imageio;
use crate::learn::Method as _;
use crate::plan::Plan;
use crate::record::Playback;

/// What a dry run reads and writes.
#[derive(Debug, Clone)]
pub struct DryRunOptions {
    pub recording: PathBuf,
    pub goals: PathBuf,
    pub out: PathBuf,
}

/// A goal of the CSV.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalSpec {
    Joints(Vec<f64>),
    Images([PathBuf; 2]),
}

/// A goal and when it fires (seconds from the recording's first pair).
#[derive(Debug, Clone, PartialEq)]
pub struct TimedGoal {
    pub t_s: f64,
    pub goal: GoalSpec,
}

/// Reads a goals CSV: `t_s,a,b,c` (learned joint angles, degrees) or
/// `t_s,CAM0.png,CAM1.png` (paths relative to the CSV's folder), one goal
/// per line, in time order; `#` comments, blank lines and a header line
/// starting with `t_s` are skipped.
pub fn read_goals(path: &Path, n_joints: usize) -> Result<Vec<TimedGoal>, BadInput> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| BadInput(format!("--goals {}: {e}", path.display())))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut goals: Vec<TimedGoal> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("t_s") {
            continue;
        }
        let at = |msg: String| BadInput(format!("{}:{}: {msg}", path.display(), k + 1));
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let t_s: f64 = fields[0]
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| at(format!("t_s `{}`: expected seconds ≥ 0", fields[0])))?;
        if goals.last().is_some_and(|g| g.t_s > t_s) {
            return Err(at(format!("t_s {t_s} is earlier than the goal before it")));
        }
        let rest = &fields[1..];
        let numbers: Option<Vec<f64>> = rest.iter().map(|f| f.parse().ok()).collect();
        let goal = match numbers {
            Some(q) if q.len() == n_joints => GoalSpec::Joints(q),
            Some(q) => {
                return Err(at(format!(
                    "{} angles: expected {n_joints} (one per learned joint)",
                    q.len()
                )));
            }
            None if rest.len() == 2 => GoalSpec::Images([dir.join(rest[0]), dir.join(rest[1])]),
            None => {
                return Err(at(format!(
                    "expected `t_s,{}` angles or `t_s,CAM0.png,CAM1.png`",
                    n_joints
                )));
            }
        };
        goals.push(TimedGoal { t_s, goal });
    }
    Ok(goals)
}

/// Lines the log writes, each a JSON object.
struct Log {
    out: BufWriter<File>,
}

impl Log {
    fn line(&mut self, v: serde_json::Value) -> anyhow::Result<()> {
        writeln!(self.out, "{v}")?;
        Ok(())
    }
}

/// Where the plan's timing puts the commanded arm `dt_s` after it started.
fn commanded_at(start: &[f64], plan: &Plan, dt_s: f64) -> Vec<f64> {
    let mut from = (0.0, start);
    for w in &plan.waypoints {
        if dt_s <= w.t_s {
            let span = w.t_s - from.0;
            let f = if span > 0.0 {
                ((dt_s - from.0) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return from
                .1
                .iter()
                .zip(&w.joints_deg)
                .map(|(a, b)| a + f * (b - a))
                .collect();
        }
        from = (w.t_s, &w.joints_deg);
    }
    from.1.to_vec()
}

/// A plan under way, for the divergence log.
struct UnderWay {
    start_t_ns: u64,
    start: Vec<f64>,
    plan: Plan,
}

/// Runs the dry run; returns a one-line summary.
pub fn run(cfg: &Config, planning: &Planning, opts: &DryRunOptions) -> anyhow::Result<String> {
    let n = cfg.n_learned();
    let goals = read_goals(&opts.goals, n)?;
    let exec = execution_model(cfg)?;
    let mut estimator = Estimator::new(planning.model.clone(), &planning.model_cfg, cfg)?;
    let (controller, mut arm) = sim_arm(cfg)?;
    let sim = controller.handle();
    let mut cams: [Box<dyn FrameSource>; 2] = [
        Box::new(Playback::open(&opts.recording, 0, None, false)?),
        Box::new(Playback::open(&opts.recording, 1, None, false)?),
    ];
    let fps = Playback::open(&opts.recording, 0, None, false)?
        .reader()
        .info()
        .map_or(cfg.capture.fps, |i| i.fps);
    let [c0, c1] = &mut cams;
    let mut pairs =
        PairedSources::new(c0.as_mut(), c1.as_mut(), cfg.capture.pair_tolerance_ns(fps));
    let file = File::create(&opts.out)
        .with_context(|| format!("creating the dry-run log {}", opts.out.display()))?;
    let mut log = Log {
        out: BufWriter::new(file),
    };
    log.line(json!({
        "dry_run": {
            "recording": opts.recording.display().to_string(),
            "goals": goals.len(),
            "method": planning.model.pipeline.name(),
        }
    }))?;
    let mut next_goal = 0;
    let mut first_t = None;
    let mut under_way: Option<UnderWay> = None;
    let mut seen_lines = 0;
    let (mut estimated, mut accepted, mut diverged) = (0u64, 0u64, 0u64);
    while let Some(pair) = pairs.next_pair()? {
        let t_ns = pair.t_ns();
        let t0 = *first_t.get_or_insert(t_ns);
        let t_s = (t_ns - t0) as f64 / 1e9;
        while next_goal < goals.len() && goals[next_goal].t_s <= t_s {
            let g = &goals[next_goal];
            let plan = fire(cfg, planning, &exec, &mut arm, next_goal, g, &mut log)?;
            for r in sim.received().iter().skip(seen_lines) {
                let word = r.line.split_whitespace().next().unwrap_or("");
                if !matches!(word.to_ascii_uppercase().as_str(), "W2" | "STATUS") {
                    log.line(json!({ "serial": format!("{}\r", r.line) }))?;
                }
            }
            seen_lines = sim.received().len();
            if let Some((start, plan)) = plan {
                accepted += 1;
                under_way = Some(UnderWay {
                    start_t_ns: t_ns,
                    start,
                    plan,
                });
            }
            next_goal += 1;
        }
        let e = estimator
            .estimate(&pair)
            .with_context(|| format!("the pair at {t_ns} ns"))?;
        estimated += 1;
        let mut line = json!({
            "t_ns": t_ns,
            "angles_deg": e.mean,
            "sigma_deg": e.sigma,
        });
        if let Some(u) = &under_way {
            let dt = (t_ns - u.start_t_ns) as f64 / 1e9;
            if dt <= u.plan.duration_s {
                let q = commanded_at(&u.start, &u.plan, dt);
                let worst = q
                    .iter()
                    .zip(&e.mean)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let over = worst > cfg.daemon.divergence_deg;
                diverged += u64::from(over);
                line["commanded_deg"] = json!(q);
                line["divergence_deg"] = json!(worst);
                line["diverged"] = json!(over);
            } else {
                under_way = None;
            }
        }
        log.line(line)?;
    }
    for (k, g) in goals.iter().enumerate().skip(next_goal) {
        log.line(json!({ "goal": k, "t_s": g.t_s, "skipped": "after the recording's last pair" }))?;
    }
    log.out.flush()?;
    drop(controller);
    Ok(format!(
        "dry run: {estimated} pairs estimated, {} goals ({accepted} accepted), {diverged} estimates beyond daemon.divergence_deg of the commanded arm; log {}",
        goals.len(),
        opts.out.display()
    ))
}

/// Plans goal `k` from the controller's position and streams it; returns
/// the start (learned joints) and the plan when it was accepted.
fn fire(
    cfg: &Config,
    planning: &Planning,
    exec: &crate::plan::ExecutionModel,
    arm: &mut dyn Arm,
    k: usize,
    g: &TimedGoal,
    log: &mut Log,
) -> anyhow::Result<Option<(Vec<f64>, Plan)>> {
    let images;
    let valid = match &g.goal {
        GoalSpec::Joints(q) => ValidGoal::Joints(q.clone()),
        GoalSpec::Images(paths) => {
            images = [
                imageio::read_picture(&paths[0])?,
                imageio::read_picture(&paths[1])?,
            ];
            picture_goal(&images)
        }
    };
    let goal = goal_angles(
        &valid,
        &planning.model,
        &planning.model_cfg,
        cfg,
        cfg.daemon.max_goal_sigma_deg,
    );
    let GoalAngles { mean, sigma } = match goal {
        Ok(a) => a,
        Err(r) => {
            log.line(
                json!({ "goal": k, "t_s": g.t_s, "rejected": r.reason.name(), "why": r.message }),
            )?;
            return Ok(None);
        }
    };
    let position = arm
        .position()
        .context("reading the simulated controller's position")?;
    let start: Vec<f64> = cfg
        .arm
        .learned
        .iter()
        .map(|&i| position.joints_deg[i])
        .collect();
    let plan = match plan_goal(cfg, planning, exec, &start, &mean) {
        Ok(p) => p,
        Err(r) => {
            log.line(json!({ "goal": k, "t_s": g.t_s, "goal_deg": mean, "rejected": r.reason.name(), "why": r.message }))?;
            return Ok(None);
        }
    };
    let waypoints: Vec<&[f64]> = plan
        .waypoints
        .iter()
        .map(|w| w.joints_deg.as_slice())
        .collect();
    log.line(json!({
        "goal": k,
        "t_s": g.t_s,
        "goal_deg": mean,
        "goal_sigma_deg": sigma,
        "start_deg": start,
        "plan": {
            "nodes": plan.nodes,
            "waypoints": waypoints,
            "length_deg": plan.length_deg,
            "duration_s": plan.duration_s,
            "graph": plan.graph.name(),
        }
    }))?;
    let full: Vec<Waypoint> = plan
        .waypoints
        .iter()
        .map(|w| Waypoint::new(cfg.arm.full_joints(&w.joints_deg)))
        .collect();
    let mut reached = Vec::new();
    let result = arm.stream(&full, &mut |p: Progress| {
        if let Progress::Reached {
            index, position, ..
        } = p
        {
            reached.push((index, position.joints_deg));
        }
    });
    for (index, q) in reached {
        log.line(json!({ "goal": k, "reached": index, "position_deg": q }))?;
    }
    if let Err(e) = result {
        log.line(json!({ "goal": k, "aborted": "DriverFault", "why": e.to_string() }))?;
    }
    Ok(Some((start, plan)))
}

/// An image goal as the IPC would carry it: two gray frames.
fn picture_goal(images: &[Picture; 2]) -> ValidGoal<'_> {
    use super::client::GoalImage;
    ValidGoal::Images {
        format: [images[0].code(), images[1].code()],
        cam0: images[0].bytes(),
        cam1: images[1].bytes(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goals(text: &str) -> Result<Vec<TimedGoal>, BadInput> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.csv");
        std::fs::write(&p, text).unwrap();
        read_goals(&p, 3)
    }

    #[test]
    fn goal_lines_are_angles_or_image_pairs() {
        let g = goals("t_s,goal\n# a comment\n\n0.5,1,2,3\n1.0,a.png,b.png\n").unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].goal, GoalSpec::Joints(vec![1.0, 2.0, 3.0]));
        match &g[1].goal {
            GoalSpec::Images([a, b]) => assert!(a.ends_with("a.png") && b.ends_with("b.png")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_goal_lines_name_the_line_and_what_was_expected() {
        let e = goals("0.5,1,2\n").unwrap_err().0;
        assert!(e.contains("g.csv:1") && e.contains("expected 3"), "{e}");
        let e = goals("1.0,1,2,3\n0.5,1,2,3\n").unwrap_err().0;
        assert!(e.contains("g.csv:2") && e.contains("earlier"), "{e}");
        let e = goals("-1,1,2,3\n").unwrap_err().0;
        assert!(e.contains("t_s `-1`"), "{e}");
        let e = goals("0.5,x.png\n").unwrap_err().0;
        assert!(e.contains("CAM0.png,CAM1.png"), "{e}");
    }
}
