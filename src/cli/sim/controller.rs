//! `visroad sim controller`: the simulated CRS controller on a
//! pseudo-terminal, for `screen`, `visroad arm --port`, or the daemon. The
//! first stdout line is the slave path; received commands are logged on
//! stderr. Runs until interrupted.

use std::io::Write as _;
use std::time::Duration;

use clap::Args;
use visroad_crs::serialport::SerialPort as _;
use visroad_crs::sim::SimController;

use crate::cli::Context;

#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// Baud rate every byte is paced at (default: serial.baud).
    #[arg(long)]
    baud: Option<u32>,
    /// Start homed (default: crs.sim.start_homed; a real controller starts unhomed).
    #[arg(long)]
    homed: bool,
    /// Start in ACI mode, as a C500 does before the terminal handshake.
    #[arg(long)]
    aci: bool,
}

pub fn run(ctx: &Context, args: ControllerArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let mut sim = visroad::rig::crs::sim_settings(cfg)?;
    if let Some(b) = args.baud {
        anyhow::ensure!(b > 0, "--baud must be a positive baud rate such as 38400");
        sim.baud = b;
    }
    sim.start_homed |= args.homed;
    sim.start_in_aci |= args.aci;
    let summary = format!(
        "RAPL-II {} ({}) at {} baud, {}, {}",
        sim.version,
        sim.robot,
        sim.baud,
        if sim.start_homed {
            "homed"
        } else {
            "not homed"
        },
        if sim.start_in_aci {
            "in ACI mode"
        } else {
            "in terminal mode"
        }
    );
    // The slave stays open here so the master never sees a hang-up while
    // clients come and go.
    let (controller, slave) = SimController::pair(sim, Some(visroad::rig::crs::world(cfg)))?;
    let path = slave.name().unwrap_or_default();
    println!("{path}");
    std::io::stdout().flush()?;
    eprintln!("simulated CRS controller {summary} on {path}; Ctrl-C stops it");
    let handle = controller.handle();
    let mut seen = 0;
    loop {
        std::thread::sleep(Duration::from_millis(100));
        let received = handle.received();
        for r in &received[seen.min(received.len())..] {
            tracing::info!(line = %r.line, "received");
        }
        seen = received.len();
    }
}
