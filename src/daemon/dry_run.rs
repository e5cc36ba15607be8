//! `visroad daemon --dry-run`: the whole pipeline on a recording, through
//! the daemon's own control plane ([`ControlCore`]). Frame pairs are
//! estimated as fast as they can be read, in recorded order, and each
//! pair's capture time is the control plane's `now`; goals (and halts)
//! from a CSV fire when recorded time passes their `t_s`; the serial
//! thread's part is played by a [`DryArm`] that follows each plan on its
//! own timing in recorded time. So preemption, halts, position freshness
//! and every refusal are decided exactly as online. The recorded arm does
//! not follow the commands, so supervision is off: divergence is logged,
//! never acted on (each estimate while a plan is under way is compared
//! with where the commanded arm is at that recorded instant). The front
//! end's view verdicts reach the control plane as online, so a recorded
//! camera that was moved or covered halts the goal in flight and refuses
//! the next, logged as `{"view": camera, "disturbed": why}` lines.
//!
//! The log is JSON lines of estimates, goals, plans, waypoints reached,
//! halts and how each goal ended. Nothing in it comes from the wall clock,
//! so the same recording, model and goals give a byte-identical log.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde_json::json;
use visroad_camera::pairing::PairedSources;
use visroad_camera::{FrameSource, Picture};
use visroad_ipc::{Mode, ValidGoal};

use super::control_core::{ControlCore, ControlSettings, Goal, Input};
use super::dry_arm::DryArm;
use super::dry_log::{Log, Planned};
use super::estimator::{Estimator, ViewReports};
use super::goal_input::goal_angles;
use crate::bundle::Planning;
use crate::config::Config;
use crate::error::BadInput;
use crate::imageio;
use crate::learn::Method as _;
use crate::learn::gating::Rule;
use crate::record::Playback;
use crate::rig::crs::execution_model;

/// What a dry run reads and writes.
#[derive(Debug, Clone)]
pub struct DryRunOptions {
    pub recording: PathBuf,
    pub goals: PathBuf,
    pub out: PathBuf,
}

/// A line of the goals CSV.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalSpec {
    Joints(Vec<f64>),
    Images([PathBuf; 2]),
    /// `visroad halt` at that instant.
    Halt,
}

/// A goal and when it fires (seconds from the recording's first pair).
#[derive(Debug, Clone, PartialEq)]
pub struct TimedGoal {
    pub t_s: f64,
    pub goal: GoalSpec,
}

/// Reads a goals CSV: `t_s,a,b,c` (learned joint angles, degrees),
/// `t_s,CAM0.png,CAM1.png` (paths relative to the CSV's folder) or
/// `t_s,halt`, one a line, in time order; `#` comments, blank lines and a header line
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
            None if rest.len() == 1 && rest[0].eq_ignore_ascii_case("halt") => GoalSpec::Halt,
            None if rest.len() == 2 => GoalSpec::Images([dir.join(rest[0]), dir.join(rest[1])]),
            None => {
                return Err(at(format!(
                    "expected `t_s,{}` angles, `t_s,CAM0.png,CAM1.png` or `t_s,halt`",
                    n_joints
                )));
            }
        };
        goals.push(TimedGoal { t_s, goal });
    }
    Ok(goals)
}

/// Runs the dry run; returns a one-line summary.
pub fn run(cfg: &Config, planning: &Planning, opts: &DryRunOptions) -> anyhow::Result<String> {
    let goals = read_goals(&opts.goals, cfg.n_learned())?;
    let mut estimator = Estimator::new(planning.model.clone(), &planning.model_cfg, cfg)?;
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
    let mut log = Log::new(BufWriter::new(file));
    log.line(json!({
        "dry_run": {
            "recording": opts.recording.display().to_string(),
            "goals": goals.len(),
            "method": planning.model.pipeline.name(),
        }
    }))?;
    let mut settings = ControlSettings::from_config(cfg, Mode::DryRun);
    // The recorded arm does not follow the commands: nothing to supervise.
    settings.supervise = false;
    let planner = Planned::new(cfg, planning, execution_model(cfg)?);
    let mut run = Run {
        core: ControlCore::new(settings, cfg.arm.clone(), planner),
        arm: DryArm::new(cfg.arm.clone(), cfg.crs.sim.start_deg.clone()),
        log,
    };
    let mut next_goal = 0;
    let (mut first_t, mut last_t) = (None, 0);
    let (mut estimated, mut diverged) = (0u64, 0u64);
    let mut views = ViewReports::default();
    while let Some(pair) = pairs.next_pair()? {
        let t_ns = pair.t_ns();
        last_t = t_ns;
        let t0 = *first_t.get_or_insert(t_ns);
        let t_s = (t_ns - t0) as f64 / 1e9;
        let moved = run.arm.advance(t_ns);
        run.arm_events(moved, t_ns)?;
        let reading = run.arm.reading(t_ns);
        run.feed(Input::Arm(super::serial::ArmEvent::Position(reading)), t_ns)?;
        while next_goal < goals.len() && goals[next_goal].t_s <= t_s {
            let input = goal_input(cfg, planning, next_goal, &goals[next_goal])?;
            run.log.fired(next_goal, goals[next_goal].t_s);
            run.feed(input, t_ns)?;
            next_goal += 1;
        }
        let e = estimator
            .estimate(&pair)
            .with_context(|| format!("the pair at {t_ns} ns"))?;
        estimated += 1;
        // As in the daemon: a changed view verdict before the estimate.
        for (camera, disturbed) in views.changes(estimator.view_health()) {
            run.log
                .line(json!({ "t_ns": t_ns, "view": camera, "disturbed": disturbed }))?;
            run.feed(Input::View { camera, disturbed }, t_ns)?;
        }
        let mut line = json!({
            "t_ns": t_ns,
            "angles_deg": e.mean,
            "sigma_deg": e.sigma,
        });
        if let Some(q) = run.arm.commanded() {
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
        }
        run.log.line(line)?;
        run.feed(Input::Estimate(e), t_ns)?;
        run.feed(Input::Tick, t_ns)?;
    }
    for (k, g) in goals.iter().enumerate().skip(next_goal) {
        run.log.line(
            json!({ "goal": k, "t_s": g.t_s, "skipped": "after the recording's last pair" }),
        )?;
    }
    // The end of the recording stops the daemon: the goal in flight is halted.
    run.feed(Input::Shutdown, last_t)?;
    let accepted = run.log.accepted();
    run.log.finish()?;
    Ok(format!(
        "dry run: {estimated} pairs estimated, {} goals ({accepted} accepted), {diverged} estimates beyond daemon.divergence_deg of the commanded arm; log {}",
        goals.len(),
        opts.out.display()
    ))
}

/// The control plane, the dry arm and the log.
struct Run<'a> {
    core: ControlCore<Planned<'a>>,
    arm: DryArm,
    log: Log,
}

impl Run<'_> {
    /// One input through the control plane, and every effect carried out
    /// (the arm's answers fed back in, in order) at recorded time `t_ns`.
    fn feed(&mut self, input: Input, t_ns: u64) -> anyhow::Result<()> {
        let mut queue = std::collections::VecDeque::from([input]);
        // The arm answers at once in recorded time; a loop would never end.
        let mut left = 10_000;
        while let Some(i) = queue.pop_front() {
            left -= 1;
            anyhow::ensure!(left > 0, "the control plane did not settle at {t_ns} ns");
            for effect in self.core.on(i, t_ns) {
                let planned = self.core.planner().last();
                self.log.effect(&effect, planned.as_ref())?;
                queue.extend(
                    self.arm_effect(effect, planned, t_ns)
                        .into_iter()
                        .map(Input::Arm),
                );
            }
        }
        Ok(())
    }

    fn arm_events(
        &mut self,
        events: Vec<super::serial::ArmEvent>,
        t_ns: u64,
    ) -> anyhow::Result<()> {
        for e in events {
            self.feed(Input::Arm(e), t_ns)?;
        }
        Ok(())
    }

    /// What the serial thread would answer.
    fn arm_effect(
        &mut self,
        effect: super::control_core::Effect,
        planned: Option<super::dry_log::LastPlan>,
        t_ns: u64,
    ) -> Vec<super::serial::ArmEvent> {
        use super::control_core::{ArmOut, Effect};
        use super::serial::ArmEvent;
        match effect {
            Effect::Arm(ArmOut::Read) => vec![ArmEvent::Read(Ok(self.arm.reading(t_ns)))],
            Effect::Arm(ArmOut::Execute { plan_id, .. }) => match planned {
                Some(p) => self.arm.execute(plan_id, p.plan, t_ns),
                None => vec![ArmEvent::Finished {
                    plan_id,
                    result: Err(visroad_crs::ArmError::NotReady(visroad_crs::State::Idle)),
                    halted: false,
                }],
            },
            Effect::Halt { token, .. } => {
                let mut out = self.arm.halt(t_ns);
                out.push(ArmEvent::Halted {
                    token,
                    result: Ok(()),
                });
                out
            }
            _ => Vec::new(),
        }
    }
}

/// Goal `k` of the CSV as the control plane's input (an image goal is
/// estimated here: recorded time stands still meanwhile).
fn goal_input(cfg: &Config, planning: &Planning, k: usize, g: &TimedGoal) -> anyhow::Result<Input> {
    let (ticket, request_id) = (k as u64 + 1, k as u64 + 1);
    let images;
    let valid = match &g.goal {
        GoalSpec::Halt => return Ok(Input::Halt { ticket, request_id }),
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
        &Rule::from_config(cfg),
    );
    Ok(match goal {
        Ok(angles) => Input::Goal(Goal {
            ticket,
            request_id,
            angles,
        }),
        Err(refusal) => Input::GoalRefused {
            ticket,
            request_id,
            refusal,
        },
    })
}

/// An image goal as the IPC would carry it: two frames, gray or colour.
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
