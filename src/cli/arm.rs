//! `visroad arm ...`: bring-up of the CRS controller over its serial port
//! (or, with `--dry-run`, an in-process simulated controller): status,
//! position, home, ready, one move, or a stream of waypoints from a CSV.
//! Ctrl-C during a move halts the arm; a second Ctrl-C exits at once.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand};
use visroad_crs::sim::SimController;
use visroad_crs::{
    Arm, ArmError, ControllerInfo, CrsArm, HaltSignal, Percent, Position, Progress,
    SerialTransport, Waypoint,
};

use super::devices::PortArg;
use super::exit::BadInput;
use super::stats::p50_p95;
use super::{Angles, Context, check_learned_count, progress, waypoints_csv};
use visroad::config::Config;

#[derive(Debug, Args)]
pub struct ArmArgs {
    #[command(flatten)]
    port: PortArg,
    /// Talk to an in-process simulated controller (homed, powered) instead of a port.
    #[arg(long, global = true, conflicts_with = "port")]
    dry_run: bool,
    #[command(subcommand)]
    action: ArmAction,
}

#[derive(Debug, Subcommand)]
enum ArmAction {
    /// Controller version, speed, and the homed/limp/done flags.
    Status,
    /// Where the arm is: every joint in degrees and encoder pulses.
    Where,
    /// Calibrate the arm (HOME); needed once after the controller powers up.
    Home,
    /// Move to the READY pose.
    Ready,
    /// Move the learned joints to absolute angles; the others hold their fixed angles.
    Move {
        /// Learned joint angles in degrees, comma-separated (default: waist,shoulder,elbow).
        #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
        joints: Angles,
        /// SPEED for the move, percent of full (at most crs.max_speed_percent).
        #[arg(long, value_name = "PERCENT")]
        speed: Option<u8>,
    },
    /// Move through waypoints one at a time, each watched to within tolerance.
    Stream {
        /// CSV with a header j0_deg,j1_deg,... (one column per learned joint), one row per waypoint.
        #[arg(long, value_name = "FILE.csv")]
        waypoints: PathBuf,
        /// SPEED for every move, percent of full (at most crs.max_speed_percent).
        #[arg(long, value_name = "PERCENT")]
        speed: Option<u8>,
    },
}

pub fn run(ctx: &Context, args: ArmArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    // Targets are checked before the port is opened: connecting already
    // sends `SPEED`, and nothing may reach the controller for a command
    // that is refused.
    let targets = match &args.action {
        ArmAction::Move { joints, speed } => vec![waypoint(cfg, &joints.0, *speed, "--joints")?],
        ArmAction::Stream { waypoints, speed } => read_waypoints(cfg, waypoints, *speed)?,
        _ => Vec::new(),
    };
    // A dry run's controller lives as long as the driver talking to it.
    let (mut arm, _sim) = open(cfg, &args)?;
    install_ctrl_c(arm.halt_signal())?;
    let info = arm.connect().context("connecting to the controller")?;
    if !ctx.quiet {
        report_connect(&info);
    }
    match args.action {
        ArmAction::Status => {
            print_status(&info.status);
            Ok(())
        }
        ArmAction::Where => {
            print_position(cfg, "position", &info.position);
            Ok(())
        }
        ArmAction::Home => {
            let p = arm.home()?;
            print_position(cfg, "homed at", &p);
            Ok(())
        }
        ArmAction::Ready => {
            let p = arm.ready()?;
            print_position(cfg, "at READY", &p);
            Ok(())
        }
        ArmAction::Move { .. } => {
            let wp = &targets[0];
            arm.position()?;
            let t0 = Instant::now();
            let p = arm.move_to(wp)?;
            let err = max_diff(&p.joints_deg, &wp.joints_deg);
            print_position(cfg, "reached", &p);
            println!(
                "move took {:.2} s; largest joint error {err:.4} deg",
                t0.elapsed().as_secs_f64()
            );
            Ok(())
        }
        ArmAction::Stream { .. } => stream(ctx, &mut arm, &targets),
    }
}

fn open(
    cfg: &Config,
    args: &ArmArgs,
) -> anyhow::Result<(CrsArm<SerialTransport>, Option<SimController>)> {
    if args.dry_run {
        eprintln!("dry run: in-process simulated controller");
    }
    visroad::rig::open_arm(&args.port.apply(cfg), args.dry_run)
}

/// First Ctrl-C: halt the move in flight; second: exit.
fn install_ctrl_c(halt: HaltSignal) -> anyhow::Result<()> {
    let mut pressed = false;
    ctrlc::set_handler(move || {
        if pressed {
            std::process::exit(130);
        }
        pressed = true;
        eprintln!("halting (Ctrl-C again to exit at once)");
        halt.raise();
    })
    .context("installing the Ctrl-C handler")
}

fn report_connect(info: &ControllerInfo) {
    eprintln!(
        "connected: RAPL-II {} ({}), {:?}, echo {}{}",
        info.status.version,
        info.status.robot,
        info.state,
        if info.echo { "on" } else { "off" },
        if info.via_aci {
            ", after the ACI handshake"
        } else {
            ""
        }
    );
}

fn flags(v: &[bool]) -> String {
    v.iter().map(|&b| if b { 'Y' } else { 'N' }).collect()
}

fn print_status(s: &visroad_crs::codec::Status) {
    println!("version      RAPL-II {} ({})", s.version, s.robot);
    println!("speed        {}% of full", s.speed_percent);
    println!("homed        {}", if s.is_homed() { "yes" } else { "no" });
    println!(
        "limp         {}",
        if s.is_limp() {
            "yes (arm power off)"
        } else {
            "no"
        }
    );
    println!("moving       {}", if s.all_done() { "no" } else { "yes" });
    println!(
        "axis flags   DONE {}  LIMP {}  HOMED {}  LOCK {}",
        flags(&s.done),
        flags(&s.limp),
        flags(&s.homed),
        flags(&s.lock)
    );
    match &s.last_error {
        Some(e) => println!("last error   {e}"),
        None => println!("last error   none"),
    }
}

fn print_position(cfg: &Config, what: &str, p: &Position) {
    println!("{what}:");
    for (k, ((j, deg), pulses)) in cfg
        .arm
        .joints
        .iter()
        .zip(&p.joints_deg)
        .zip(&p.pulses)
        .enumerate()
    {
        let learned = if cfg.arm.learned.contains(&k) {
            " (learned)"
        } else {
            ""
        };
        println!(
            "  {:<12} {deg:>10.4} deg  {pulses:>+9} pulses{learned}",
            j.name
        );
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A full-arm waypoint from learned-joint angles (the others at their
/// fixed angles), refused unless every angle lies inside its joint's hard
/// limits and the speed inside crs.max_speed_percent; the driver checks
/// both again before sending.
fn waypoint(
    cfg: &Config,
    learned: &[f64],
    speed: Option<u8>,
    what: &str,
) -> anyhow::Result<Waypoint> {
    check_learned_count(cfg, learned, what)?;
    for (j, &a) in cfg.arm.learned_joints().zip(learned) {
        let [lo, hi] = j.limits_deg;
        if !(a >= lo && a <= hi) {
            return Err(BadInput(format!(
                "{what}: {} at {a} deg is outside its limits {lo} to {hi} deg",
                j.name
            ))
            .into());
        }
    }
    let max = cfg.crs.max_speed_percent;
    let speed = speed
        .map(|s| {
            Percent::new(s).filter(|_| s <= max).ok_or_else(|| {
                BadInput(format!(
                    "--speed {s}: expected a percent, 1 to {max} (crs.max_speed_percent)"
                ))
            })
        })
        .transpose()?;
    Ok(Waypoint {
        joints_deg: cfg.arm.full_joints(learned),
        speed,
    })
}

/// The checked waypoints of the CSV file `path`.
fn read_waypoints(
    cfg: &Config,
    path: &std::path::Path,
    speed: Option<u8>,
) -> anyhow::Result<Vec<Waypoint>> {
    let text = visroad::input_file::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))?;
    let rows = waypoints_csv::parse(path, &text, cfg.n_learned())?;
    rows.iter()
        .enumerate()
        .map(|(i, r)| waypoint(cfg, r, speed, &format!("{} row {}", path.display(), i + 2)))
        .collect()
}

fn stream(
    ctx: &Context,
    arm: &mut CrsArm<SerialTransport>,
    wps: &[Waypoint],
) -> anyhow::Result<()> {
    arm.position()?;
    let bar = progress::bar(wps.len() as u64, "waypoints", ctx.quiet);
    let t0 = Instant::now();
    let result = arm.stream(wps, &mut |p: Progress| match p {
        Progress::Reached { .. } => bar.inc(1),
        Progress::Unsolicited(lines) => bar.println(format!("controller: {}", lines.join(" | "))),
        Progress::Failed { index, error } => {
            bar.println(format!("waypoint {index} failed: {error}"))
        }
        _ => {}
    });
    bar.finish_and_clear();
    let report =
        result.map_err(|e: ArmError| anyhow::Error::new(e).context("streaming waypoints"))?;
    let mut ms: Vec<f64> = report
        .per_waypoint
        .iter()
        .map(|d| d.as_secs_f64() * 1000.0)
        .collect();
    let (p50, p95) = p50_p95(&mut ms);
    println!(
        "reached {} waypoints in {:.2} s (per waypoint p50 {p50:.0} ms, p95 {p95:.0} ms); largest joint error {:.4} deg",
        report.reached,
        t0.elapsed().as_secs_f64(),
        report.max_error_deg
    );
    Ok(())
}
