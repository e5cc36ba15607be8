//! `visroad goal`: send a goal (an image pair or joint angles) to the
//! running daemon and print its life: Accepted or Rejected, then (with
//! `--wait`) every Progress and the final Done or Aborted.
//!
//! The client has no deadline of its own: it follows the goal for as long
//! as the daemon lives and speaks, so its exit status is the goal's. A
//! daemon that dies is noticed within a second (its process is checked
//! every 0.1 s), one that is hung after `--timeout-s` of silence.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::bail;
use clap::Args;
use visroad_ipc::{AbortReason, GoalEvent, GoalResponse, RejectReason, WireCode};

use super::exit::BadInput;
use super::{Angles, Context, check_learned_count};
use visroad::config::seconds;
use visroad::daemon::client::{IpcClient, fresh_request_id, image_goal, joint_goal};
use visroad::imageio;

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("goal").required(true).args(["images", "joints"])))]
pub struct GoalArgs {
    /// Goal as an image pair: camera 0's and camera 1's view of the arm at the goal (PNG).
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    images: Option<Vec<PathBuf>>,
    /// Goal as learned joint angles in degrees, e.g. 10,20,-30.
    #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
    joints: Option<Angles>,
    /// Follow the goal until Done or Aborted (otherwise stop at Accepted).
    #[arg(long)]
    wait: bool,
    /// One JSON object per response instead of text.
    #[arg(long)]
    json: bool,
    /// Give up when the daemon has sent neither a response nor its status (every 0.25 s) for this
    /// many seconds: it is hung. A long goal never times out while the daemon runs, and a daemon
    /// that dies is noticed within a second whatever this is.
    #[arg(long, value_name = "S", default_value = "10", value_parser = |s: &str| seconds::GOAL_WAIT.parse(s))]
    timeout_s: Duration,
}

pub fn run(ctx: &Context, args: GoalArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let id = fresh_request_id();
    let (header, payload) = match (&args.joints, &args.images) {
        (Some(Angles(q)), _) => {
            check_learned_count(cfg, q, "--joints")?;
            (joint_goal(id, q), Vec::new())
        }
        (None, Some(paths)) => {
            let pair = [
                imageio::read_picture(&paths[0])?,
                imageio::read_picture(&paths[1])?,
            ];
            image_goal(id, [&pair[0], &pair[1]])
        }
        (None, None) => unreachable!("clap requires --images or --joints"),
    };
    let prefix = &cfg.daemon.ipc_prefix;
    let client = IpcClient::connect(prefix)?;
    let Some(stream) = client.send_goal(header, &payload)? else {
        bail!(
            "no visroad daemon is serving goals in IPC domain `{prefix}` (is `visroad daemon` running with the same daemon.ipc_prefix?)"
        );
    };
    let mut watch = client.watch(stream, args.timeout_s)?;
    let n = cfg.n_learned();
    loop {
        let r = watch.next_response()?;
        print_response(&r, n, args.json);
        match GoalEvent::try_from(r.event) {
            Ok(GoalEvent::Rejected) => return Err(rejected(&r)),
            Ok(GoalEvent::Aborted) => bail!("goal aborted: {}", reason(&r).unwrap_or_default()),
            Ok(GoalEvent::Done) => return Ok(()),
            Ok(GoalEvent::Accepted) if !args.wait => return Ok(()),
            Ok(_) => {}
            Err(code) => bail!("the daemon sent an unknown event code {code}"),
        }
    }
}

fn rejected(r: &GoalResponse) -> anyhow::Error {
    let msg = format!("goal rejected: {}", reason(r).unwrap_or_default());
    match RejectReason::try_from(r.reason) {
        Ok(RejectReason::BadRequest | RejectReason::OutOfLimits) => BadInput(msg).into(),
        _ => anyhow::anyhow!(msg),
    }
}

/// The reason code of a Rejected or Aborted response, followed by the
/// daemon's words for it when it sent any.
fn reason(r: &GoalResponse) -> Option<String> {
    let code = reason_code(r)?;
    Some(match r.detail.get() {
        Some(why) => format!("{code}: {why}"),
        None => code,
    })
}

fn reason_code(r: &GoalResponse) -> Option<String> {
    match GoalEvent::try_from(r.event) {
        Ok(GoalEvent::Rejected) => Some(RejectReason::describe(r.reason)),
        Ok(GoalEvent::Aborted) => Some(AbortReason::describe(r.reason)),
        _ => None,
    }
}

fn print_response(r: &GoalResponse, n: usize, json: bool) {
    let event = GoalEvent::describe(r.event);
    if json {
        let v = serde_json::json!({
            "event": event,
            "request_id": r.request_id,
            "plan_id": r.plan_id,
            "reason": reason_code(r),
            "reason_text": r.detail.get().unwrap_or(""),
            "goal_deg": &r.goal_deg[..n],
            "goal_sigma_deg": &r.goal_sigma_deg[..n],
            "position_deg": &r.position_deg[..n],
            "waypoints_total": r.waypoints_total,
            "waypoints_reached": r.waypoints_reached,
        });
        println!("{v}");
        return;
    }
    let list = |v: &[f64]| {
        v[..n]
            .iter()
            .map(|a| format!("{a:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match GoalEvent::try_from(r.event) {
        Ok(GoalEvent::Accepted) => println!(
            "accepted: plan {} with {} waypoints to [{}] ± [{}] deg",
            r.plan_id,
            r.waypoints_total,
            list(&r.goal_deg),
            list(&r.goal_sigma_deg)
        ),
        Ok(GoalEvent::Progress) => println!(
            "progress: waypoint {}/{} at [{}] deg",
            r.waypoints_reached,
            r.waypoints_total,
            list(&r.position_deg)
        ),
        Ok(GoalEvent::Done) => println!("done: arm at [{}] deg", list(&r.position_deg)),
        Ok(GoalEvent::Rejected) => println!("rejected: {}", reason(r).unwrap_or_default()),
        Ok(GoalEvent::Aborted) => println!(
            "aborted ({}) after waypoint {}/{} at [{}] deg",
            reason(r).unwrap_or_default(),
            r.waypoints_reached,
            r.waypoints_total,
            list(&r.position_deg)
        ),
        Err(_) => println!("unknown event {}", r.event),
    }
}
