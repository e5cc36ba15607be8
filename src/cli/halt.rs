//! `visroad halt`: stop the arm now and abort the daemon's current goal.

use std::time::Duration;

use anyhow::bail;
use clap::Args;

use super::Context;
use visroad::daemon::client::{IpcClient, fresh_request_id};

#[derive(Debug, Args)]
pub struct HaltArgs {
    /// Give up when the daemon has not answered within this many seconds.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    timeout_s: f64,
}

pub fn run(ctx: &Context, args: HaltArgs) -> anyhow::Result<()> {
    let prefix = &ctx.config.daemon.ipc_prefix;
    let client = IpcClient::connect(prefix)?;
    let timeout = Duration::from_secs_f64(args.timeout_s.clamp(0.1, 3600.0));
    let Some(r) = client.halt(fresh_request_id(), timeout)? else {
        bail!(
            "no visroad daemon answered a halt in IPC domain `{prefix}` within {:.1} s",
            timeout.as_secs_f64()
        );
    };
    if r.halted == 0 {
        bail!("the daemon could not halt the arm (the controller did not take HALT)");
    }
    println!(
        "halted{}",
        if r.aborted_goal == 1 {
            "; the current goal was aborted"
        } else {
            ""
        }
    );
    Ok(())
}
