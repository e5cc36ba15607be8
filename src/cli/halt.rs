//! `visroad halt`: stop the arm now and abort the daemon's current goal.

use std::time::Duration;

use anyhow::bail;
use clap::Args;

use super::Context;
use visroad::config::seconds;
use visroad::daemon::client::{IpcClient, fresh_request_id};

#[derive(Debug, Args)]
pub struct HaltArgs {
    /// Give up when the daemon has not answered within this many seconds.
    #[arg(long, value_name = "S", default_value = "5", value_parser = |s: &str| seconds::HALT_WAIT.parse(s))]
    timeout_s: Duration,
}

pub fn run(ctx: &Context, args: HaltArgs) -> anyhow::Result<()> {
    let prefix = &ctx.config.daemon.ipc_prefix;
    let client = IpcClient::connect(prefix)?;
    let timeout = args.timeout_s;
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
