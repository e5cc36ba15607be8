//! `visroad bench daemon`: the daemon in sim mode, measured from outside as
//! a client sees it. Estimate latency runs from the later frame's capture
//! timestamp to the estimate's publication (carried in each message); goal
//! latency from the client's send to the first byte of the first motion
//! command on the serial line (the daemon's fresh position read, the plan
//! and the command's own transfer included: the simulated controller stamps
//! each byte as the baud rate paces it in). Peak RSS is the whole process:
//! daemon, simulator and client.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::Args;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_ipc::{GoalEvent, WireCode as _};

use crate::cli::Context;
use crate::cli::exit::BadInput;
use crate::cli::progress::bar;
use crate::cli::stats::p50_p95;
use visroad::daemon::client::{IpcClient, joint_goal};
use visroad::daemon::notify::Notifier;
use visroad::daemon::run::{Daemon, Signals, load_model};
use visroad::learn::Method as _;
use visroad::rig::Rig;

#[derive(Debug, Args)]
pub struct DaemonBenchArgs {
    /// Trained model file [default: daemon.model from the config].
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Estimates whose latency is measured.
    #[arg(long, value_name = "N", default_value_t = 300)]
    estimates: usize,
    /// Goals whose latency is measured (each a short move, waited to Done).
    #[arg(long, value_name = "N", default_value_t = 10)]
    goals: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Peak resident set size of this process, in MiB (`VmHWM`).
fn peak_rss_mb() -> anyhow::Result<f64> {
    let status = std::fs::read_to_string("/proc/self/status")?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .context("no VmHWM in /proc/self/status")?;
    Ok(kb / 1024.0)
}

pub fn run(ctx: &Context, args: DaemonBenchArgs) -> anyhow::Result<()> {
    if args.estimates == 0 || args.goals == 0 {
        return Err(BadInput("--estimates and --goals must be at least 1".into()).into());
    }
    let mut cfg = ctx.config.clone();
    // A domain of its own, so a running daemon is not disturbed.
    cfg.daemon.ipc_prefix = format!("visroad_bench_{}_", std::process::id());
    let model_path = args
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from(&cfg.daemon.model));
    let planning = load_model(&model_path)?;
    let method = planning.model.pipeline.name().to_string();
    let nodes = planning.roadmap.len();
    let targets: Vec<Vec<f64>> = [0u32, 5]
        .iter()
        .map(|&i| planning.roadmap.node(i.min(nodes as u32 - 1)).to_vec())
        .collect();
    let daemon = Daemon::start(
        &cfg,
        planning,
        || Rig::sim(&cfg, None),
        Notifier::from_env(),
        Signals::Ignore,
        None,
    )?;
    let sim = daemon.sim().expect("sim mode").clone();
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix)?;

    let subscriber = client.estimates()?;
    let mut latency_ms = Vec::with_capacity(args.estimates);
    let progress = bar(args.estimates as u64, "estimates", ctx.quiet);
    let deadline = Instant::now() + Duration::from_secs(60 + args.estimates as u64);
    while latency_ms.len() < args.estimates {
        if Instant::now() > deadline {
            bail!("only {} estimates arrived", latency_ms.len());
        }
        client.wait(Duration::from_millis(2));
        while let Some(e) = subscriber.receive().ok().flatten() {
            latency_ms.push(e.latency_ns as f64 / 1e6);
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    let (est_p50, est_p95) = p50_p95(&mut latency_ms);

    let byte_time = Duration::from_secs_f64(10.0 / f64::from(cfg.serial.baud));
    let mut goal_ms = Vec::with_capacity(args.goals);
    let progress = bar(args.goals as u64 + 1, "goals", ctx.quiet);
    // The first goal brings the arm near the targets; it is not timed.
    // Goals arrive at arbitrary moments of the idle polling cycle, as a
    // client's would, not right after the last one ended.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.dataset);
    for k in 0..=args.goals {
        let target = &targets[k % 2];
        std::thread::sleep(Duration::from_secs_f64(rng.random_range(0.2..1.2)));
        let seen = sim.received().len();
        let sent = Instant::now();
        let Some(stream) = client.send_goal(joint_goal(k as u64 + 1, target), &[])? else {
            bail!("the benchmark's daemon is not serving goals");
        };
        loop {
            let Some(r) = stream.next(Duration::from_secs(60))? else {
                bail!("goal {k}: no response within 60 s");
            };
            match GoalEvent::try_from(r.event) {
                Ok(GoalEvent::Done) => break,
                Ok(GoalEvent::Rejected | GoalEvent::Aborted) => {
                    bail!(
                        "goal {k} to {target:?} ended {}",
                        GoalEvent::describe(r.event)
                    )
                }
                _ => {}
            }
        }
        let lines = sim.received();
        for r in lines.iter().skip(seen).take(8) {
            tracing::debug!(
                after_ms = r.at.saturating_duration_since(sent).as_secs_f64() * 1e3,
                line = %r.line,
                "goal {k}: the controller received"
            );
        }
        let first_motion = lines
            .into_iter()
            .skip(seen)
            .find(|r| {
                let w = r.line.split_whitespace().next().unwrap_or("");
                w.eq_ignore_ascii_case("POINT") || w.eq_ignore_ascii_case("MOVE")
            })
            .with_context(|| format!("goal {k}: no motion command reached the controller"))?;
        let first_byte = first_motion.at - byte_time * first_motion.line.len() as u32;
        if k > 0 {
            goal_ms.push(first_byte.saturating_duration_since(sent).as_secs_f64() * 1e3);
        }
        progress.inc(1);
    }
    progress.finish_and_clear();
    let (goal_p50, goal_p95) = p50_p95(&mut goal_ms);
    daemon.shutdown();
    let rss = peak_rss_mb()?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "estimate_ms_p50": est_p50,
                "estimate_ms_p95": est_p95,
                "goal_to_first_waypoint_ms": goal_p50,
                "goal_to_first_waypoint_ms_p95": goal_p95,
                "rss_mb": rss,
                "estimates": latency_ms.len(),
                "goals": goal_ms.len(),
                "method": method,
                "nodes": nodes,
                "model": model_path.display().to_string(),
            })
        );
    } else {
        println!(
            "model {} ({method}, {nodes} nodes), sim mode",
            model_path.display()
        );
        println!(
            "estimate latency      p50 {est_p50:7.2} ms   p95 {est_p95:7.2} ms   ({} estimates)",
            latency_ms.len()
        );
        println!(
            "goal → first command  p50 {goal_p50:7.2} ms   p95 {goal_p95:7.2} ms   ({} goals)",
            goal_ms.len()
        );
        println!("peak RSS              {rss:7.1} MiB");
    }
    Ok(())
}
