//! A client of the visroad daemon built on `visroad-ipc` and iceoryx2
//! alone (docs/ipc.md): sends a joint goal and prints each response until
//! the last one.
//!
//! ```text
//! cargo run -p visroad-ipc --example joint_goal -- visroad_ 10 -5 20
//! ```
//!
//! Run it as the daemon's user; the first argument is the daemon's
//! `daemon.ipc_prefix`, the rest the goal's learned joints in degrees.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use visroad_ipc::{
    AbortReason, GoalEvent, GoalKind, GoalRequestHeader, MAX_JOINTS, PROTOCOL_VERSION,
    RejectReason, Services, WireCode, node_config,
};

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((prefix, angles)) = args.split_first() else {
        return Err("usage: joint_goal PREFIX ANGLE_DEG...".into());
    };
    let goal = angles
        .iter()
        .map(|a| a.parse::<f64>().map_err(|e| format!("angle `{a}`: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    if goal.is_empty() || goal.len() > MAX_JOINTS {
        return Err(format!("give 1 to {MAX_JOINTS} angles, got {}", goal.len()).into());
    }
    let node = NodeBuilder::new()
        .config(&node_config(prefix)?)
        .create::<ipc::Service>()?;
    let services = Services::open(&node)?;
    let client = services
        .goal
        .client_builder()
        .initial_max_slice_len(1)
        .create()?;

    let mut header = GoalRequestHeader {
        protocol_version: PROTOCOL_VERSION,
        kind: GoalKind::Joints as u32,
        request_id: u64::from(std::process::id()),
        n_joints: goal.len() as u32,
        ..Default::default()
    };
    header.goal_deg[..goal.len()].copy_from_slice(&goal);
    // A joint goal carries no image bytes.
    let mut request = client.loan_slice_uninit(0)?;
    *request.user_header_mut() = header;
    let no_images: [u8; 0] = [];
    let pending = request.write_from_slice(&no_images).send()?;
    if pending.number_of_server_connections() == 0 {
        return Err(format!("no visroad daemon serves IPC domain `{prefix}`").into());
    }

    let deadline = Instant::now() + Duration::from_secs(120);
    while Instant::now() < deadline {
        let Some(r) = pending.receive()? else {
            node.wait(Duration::from_millis(20))?;
            continue;
        };
        let event = GoalEvent::try_from(r.event);
        let reason = match event {
            Ok(GoalEvent::Rejected) => RejectReason::describe(r.reason),
            Ok(GoalEvent::Aborted) => AbortReason::describe(r.reason),
            _ => String::new(),
        };
        // Untrusted counts are clamped, never used to index blindly.
        let n = (r.n_joints as usize).min(MAX_JOINTS);
        println!(
            "{} {reason} waypoints {}/{} position {:?} {}",
            GoalEvent::describe(r.event),
            r.waypoints_reached,
            r.waypoints_total,
            &r.position_deg[..n],
            r.detail.get().unwrap_or("")
        );
        if matches!(
            event,
            Ok(GoalEvent::Done | GoalEvent::Rejected | GoalEvent::Aborted)
        ) {
            return Ok(());
        }
    }
    Err("no final answer within 120 s".into())
}
