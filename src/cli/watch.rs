//! `visroad watch`: print the daemon's estimate stream (and its status).

use std::time::{Duration, Instant};

use anyhow::bail;
use clap::Args;
use visroad_ipc::{ArmState, CameraState, Mode, WireCode};

use super::Context;
use visroad::daemon::client::IpcClient;

/// How long to wait for the first estimate before saying no daemon runs.
const FIRST_ESTIMATE: Duration = Duration::from_secs(10);

#[derive(Debug, Args)]
pub struct WatchArgs {
    /// Stop after this many estimates [default: run until interrupted].
    #[arg(long, value_name = "N")]
    count: Option<u64>,
    /// One JSON object per estimate.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: WatchArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix)?;
    let estimates = client.estimates()?;
    let status = client.status()?;
    let names: Vec<&str> = cfg.arm.learned_joints().map(|j| j.name.as_str()).collect();
    let mut seen = 0u64;
    let mut last_status = None;
    let started = Instant::now();
    while args.count.is_none_or(|n| seen < n) {
        if !client.wait(Duration::from_millis(5)) {
            break;
        }
        if seen == 0 && started.elapsed() > FIRST_ESTIMATE {
            bail!(
                "no estimate from a visroad daemon in IPC domain `{}` within {} s (is `visroad daemon` running with the same daemon.ipc_prefix?)",
                cfg.daemon.ipc_prefix,
                FIRST_ESTIMATE.as_secs()
            );
        }
        while let Some(s) = status.receive().ok().flatten() {
            let s = *s;
            let views = [0, 1].map(|c| s.view_disturbed(c).is_some());
            let key = (s.mode, s.arm_state, s.camera_state, s.last_error_len, views);
            if last_status != Some(key) && !args.json {
                last_status = Some(key);
                let view = |c: usize| match s.view_disturbed(c) {
                    Some(why) => format!("disturbed ({why})"),
                    None => "healthy".into(),
                };
                eprintln!(
                    "status: mode {}, arm {}, cameras {} (camera 0 {}, camera 1 {}){}",
                    Mode::describe(s.mode),
                    ArmState::describe(s.arm_state),
                    CameraState::describe(s.camera_state),
                    view(0),
                    view(1),
                    s.last_error()
                        .map(|e| format!(", last error: {e}"))
                        .unwrap_or_default()
                );
            }
        }
        while let Some(e) = estimates.receive().ok().flatten() {
            let e = *e;
            let n = (e.n_joints as usize).min(e.angles_deg.len());
            if args.json {
                let v = serde_json::json!({
                    "seq": e.seq,
                    "angles_deg": &e.angles_deg[..n],
                    "sigma_deg": &e.sigma_deg[..n],
                    "t_cam_ns": [e.t_cam0_ns, e.t_cam1_ns],
                    "latency_ms": e.latency_ns as f64 / 1e6,
                });
                println!("{v}");
            } else {
                let joints: Vec<String> = (0..n)
                    .map(|j| {
                        format!(
                            "{} {:7.2}±{:.2}",
                            names.get(j).copied().unwrap_or("?"),
                            e.angles_deg[j],
                            e.sigma_deg[j]
                        )
                    })
                    .collect();
                println!(
                    "#{:<6} {}   latency {:.1} ms",
                    e.seq,
                    joints.join("  "),
                    e.latency_ns as f64 / 1e6
                );
            }
            seen += 1;
            if args.count.is_some_and(|c| seen >= c) {
                break;
            }
        }
    }
    Ok(())
}
