//! `visroad bridge`: goals and halts over a Unix socket, for users other
//! than the daemon's (docs/security.md).

use std::path::PathBuf;

use clap::Args;

use super::Context;
use super::record::stop_flag;
use visroad::daemon::bridge::{BridgeSettings, group_id, serve};

#[derive(Debug, Args)]
#[command(
    after_help = "Run it as the daemon's user. Each line on the socket is a JSON request: \
{\"op\":\"goal\",\"joints\":[A,B,C]}, {\"op\":\"halt\"} or {\"op\":\"status\"}; the answers are \
JSON lines (docs/security.md). Stops on SIGTERM or Ctrl-C and removes the socket."
)]
pub struct BridgeArgs {
    /// The socket to listen on.
    #[arg(long, value_name = "PATH", default_value = "/run/visroad/bridge.sock")]
    socket: PathBuf,
    /// Give the socket to this group (mode 0660): its members may command the arm.
    #[arg(long, value_name = "NAME")]
    group: Option<String>,
}

pub fn run(ctx: &Context, args: BridgeArgs) -> anyhow::Result<()> {
    let group = args.group.as_deref().map(group_id).transpose()?;
    let settings = BridgeSettings {
        socket: args.socket,
        group,
        prefix: ctx.config.daemon.ipc_prefix.clone(),
    };
    let stop = stop_flag()?;
    eprintln!(
        "visroad bridge on {} for IPC domain `{}`; SIGTERM or Ctrl-C stops it",
        settings.socket.display(),
        settings.prefix
    );
    serve(&settings, &stop)
}
