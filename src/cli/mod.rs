//! The `visroad` command line: global options, logging, the subcommands, and
//! the mapping of failures to exit codes (0 success, 2 bad usage or bad
//! input, 1 runtime failure).

mod arm;
mod bench;
mod bridge;
mod cameras;
mod collect;
mod config;
mod daemon;
mod dataset;
mod devices;
mod estimate;
mod eval;
pub mod exit;
mod generate;
mod goal;
mod halt;
mod plan;
mod progress;
mod record;
mod silhouettes;
mod sim;
mod stats;
mod train;
mod watch;
mod waypoints_csv;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use visroad::config::Config;

/// Moves a CRS robot arm by sight: two cameras, learned joint estimates,
/// roadmap planning.
#[derive(Debug, Parser)]
#[command(name = "visroad", version, about, long_about = None)]
pub struct Cli {
    /// Configuration file (TOML): any subset of keys over the embedded
    /// calibration/sim-a465.toml. Without it, /etc/visroad/visroad.toml and
    /// then $XDG_CONFIG_HOME/visroad/visroad.toml are applied where they exist
    /// (`visroad config show` prints the result).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    /// More log output (-v debug, -vv trace).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    /// Only warnings and errors; no progress bars.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Labelled datasets in the image-folder format.
    #[command(subcommand)]
    Dataset(dataset::DatasetCommand),
    /// The simulated arm and cameras.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Background subtraction over a dataset: writes the masks, scores them
    /// against the ground truth.
    Silhouettes(silhouettes::SilhouettesArgs),
    /// Fit the PCA basis, a reducer and the GP on a labelled dataset; write a model file.
    Train(train::TrainArgs),
    /// Accuracy of methods or of a model on held-out data (the report's Table 3.1).
    Eval(eval::EvalArgs),
    /// Joint angles ± σ from one image pair through a model.
    Estimate(estimate::EstimateArgs),
    /// A collision-free path through a model's roadmap, as timed waypoints.
    Plan(plan::PlanArgs),
    /// Speed measurements of each stage (`--json` for scripts).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Bring-up of the CRS arm controller over its serial port.
    Arm(arm::ArmArgs),
    /// The V4L2 cameras of this machine.
    #[command(subcommand)]
    Cameras(cameras::CamerasCommand),
    /// Record both cameras to an MCAP file (Foxglove opens it).
    Record(record::RecordArgs),
    /// Drive the arm through random configurations, record both cameras,
    /// and write a dataset labelled from the controller's W2 readings.
    Collect(collect::CollectArgs),
    /// The online daemon: estimates from the cameras, goals over IPC, supervised motion.
    Daemon(daemon::DaemonArgs),
    /// The effective configuration and the files it was read from.
    #[command(subcommand)]
    Config(config::ConfigCommand),
    /// Send a goal (image pair or joint angles) to the running daemon.
    Goal(goal::GoalArgs),
    /// Print the running daemon's joint-angle estimates.
    Watch(watch::WatchArgs),
    /// Stop the arm now and abort the daemon's current goal.
    Halt(halt::HaltArgs),
    /// Goals, halts and status over a Unix socket, for users other than the daemon's.
    Bridge(bridge::BridgeArgs),
    /// Man pages and shell completions (for packaging; `make` runs it).
    #[command(subcommand, hide = true)]
    Generate(generate::GenerateCommand),
}

/// What every subcommand gets: the loaded configuration and output settings.
pub struct Context {
    pub config: Config,
    /// The effective configuration as TOML (stored in model files).
    pub config_text: String,
    /// The files laid over the embedded default, lowest first.
    pub config_files: Vec<PathBuf>,
    pub quiet: bool,
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    if !matches!(cli.command, Command::Daemon(_)) {
        // Rust ignores SIGPIPE, so `visroad train … | head -1` would panic
        // in println! once head exits; the default action ends the process
        // quietly, as every Unix filter does. The daemon keeps it ignored:
        // a restarted journal must not kill what supervises the arm.
        // SAFETY: single-threaded here; only a signal disposition changes.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    init_logging(cli.verbose, cli.quiet);
    visroad::learn::progress::observe(Box::new(progress::Bars { quiet: cli.quiet }));
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let code = exit::code_for(&err);
            eprintln!("error: {}", exit::message(&err));
            ExitCode::from(code)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let files = match &cli.config {
        Some(p) => vec![p.clone()],
        None => visroad::config::search_path(),
    };
    let layered = visroad::config::load_files(&files)?;
    let ctx = Context {
        config: layered.config,
        config_text: layered.text,
        config_files: layered.files,
        quiet: cli.quiet,
    };
    match cli.command {
        Command::Dataset(cmd) => dataset::run(&ctx, cmd),
        Command::Sim(cmd) => sim::run(&ctx, cmd),
        Command::Silhouettes(args) => silhouettes::run(&ctx, args),
        Command::Train(args) => train::run(&ctx, args),
        Command::Eval(args) => eval::run(&ctx, args),
        Command::Estimate(args) => estimate::run(&ctx, args),
        Command::Plan(args) => plan::run(&ctx, args),
        Command::Bench(cmd) => bench::run(&ctx, cmd),
        Command::Arm(args) => arm::run(&ctx, args),
        Command::Cameras(cmd) => cameras::run(&ctx, cmd),
        Command::Record(args) => record::run(&ctx, args),
        Command::Collect(args) => collect::run(&ctx, args),
        Command::Daemon(args) => daemon::run(&ctx, args),
        Command::Config(cmd) => config::run(&ctx, cmd),
        Command::Goal(args) => goal::run(&ctx, args),
        Command::Watch(args) => watch::run(&ctx, args),
        Command::Bridge(args) => bridge::run(&ctx, args),
        Command::Halt(args) => halt::run(&ctx, args),
        Command::Generate(cmd) => generate::run(cmd),
    }
}

fn init_logging(verbose: u8, quiet: bool) {
    let level = match (quiet, verbose) {
        (true, _) => "warn",
        (false, 0) => "info",
        (false, 1) => "debug",
        (false, _) => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        tracing_subscriber::EnvFilter::new(format!(
            // iceoryx2 warns that it runs on its built-in defaults (no config file) in
            // every process; its errors still show, the rest from -v on. RustDDS logs
            // its own shutdown as errors (a writer removed after its event loop
            // ended); what fails for the bridge is an error of visroad's own, so
            // RustDDS speaks only from -v on.
            "visroad={level},iceoryx2_bb_loggers={},rustdds={},warn",
            if verbose > 0 { level } else { "error" },
            if verbose > 0 { level } else { "off" }
        ))
    });
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(colour_wanted())
        .with_target(false)
        .init();
}

/// Colour on stderr only for a terminal, and never when `NO_COLOR` is set
/// to anything but the empty string (no-color.org).
fn colour_wanted() -> bool {
    let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
    !no_color && std::io::IsTerminal::is_terminal(&std::io::stderr())
}

/// Checks that `angles` holds one value per learned joint; the error names
/// `what` (the argument or file row) and the learned joints.
pub fn check_learned_count(cfg: &Config, angles: &[f64], what: &str) -> Result<(), exit::BadInput> {
    let names: Vec<&str> = cfg.arm.learned_joints().map(|j| j.name.as_str()).collect();
    if angles.len() == names.len() {
        return Ok(());
    }
    Err(exit::BadInput(format!(
        "{what} has {} angles; expected {} ({})",
        angles.len(),
        names.len(),
        names.join(",")
    )))
}

/// Comma-separated degrees such as `10,20,-30`, as given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Angles(pub Vec<f64>);

impl std::str::FromStr for Angles {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        s.split(',')
            .map(|f| {
                f.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!("`{f}` is not a number of degrees (expected e.g. 10,20,-30)")
                    })
            })
            .collect::<Result<_, _>>()
            .map(Angles)
    }
}
