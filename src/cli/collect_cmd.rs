//! `visroad collect`: drives the arm through random configurations inside
//! the learned ranges and records both cameras, then writes a dataset
//! labelled from the controller's own `W2` readings. With `--sim`, the
//! simulated controller runs on a pseudo-terminal (paced at the baud rate)
//! and the cameras are the simulator rendering its joint state.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::CaptureThread;
use visroad_crs::serialport::SerialPort as _;
use visroad_crs::sim::SimController;
use visroad_crs::{Arm, CrsArm, SerialTransport, State};

use super::dataset_cmd::{LabelArgs, LabelKind};
use super::devices::DeviceArgs;
use super::exit::BadInput;
use super::{Context, arm_setup, progress};
use crate::dataset::synth::{path_is_free, sample_free};
use crate::record::collect::{CollectLabel, CollectOptions, collect};
use crate::record::live::open_cameras;
use crate::sim::Renderer;
use crate::sim::camera::{JointsNow, SimCamera};

#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Output folder: the labelled dataset and its recording.mcap.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Random configurations to visit (the report: 135).
    #[arg(long, value_name = "N", default_value_t = 135)]
    configs: usize,
    #[command(flatten)]
    label: LabelArgs,
    /// Seconds the arm holds still at each configuration [default: dataset.dwell_s, at least 0.5].
    #[arg(long, value_name = "S")]
    hold: Option<f64>,
    /// Seed of the configurations [default: seeds.dataset].
    #[arg(long)]
    seed: Option<u64>,
    /// The simulated controller and cameras instead of hardware.
    #[arg(long)]
    sim: bool,
    /// Replace a dataset or recording already in --out.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

/// Random free configurations, each reachable from the last along a free path.
fn targets(cfg: &crate::config::Config, n: usize, seed: u64, from: &[f64]) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let learned = |q: &[f64]| cfg.arm.learned.iter().map(|&i| q[i]).collect::<Vec<f64>>();
    let mut at = learned(from);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q = sample_free(cfg, &mut rng);
        if path_is_free(cfg, &at, &q) {
            out.push(cfg.arm.full_joints(&q));
            at = q;
        }
    }
    out
}

pub fn run(ctx: &Context, args: CollectArgs) -> anyhow::Result<()> {
    if args.configs == 0 || args.configs > 100_000 {
        return Err(BadInput(format!("--configs {}: expected 1 to 100000", args.configs)).into());
    }
    let hold = args.hold.unwrap_or(ctx.config.dataset.dwell_s.max(0.5));
    if !(hold > 0.0 && hold.is_finite()) {
        return Err(BadInput(format!(
            "--hold {hold}: expected a positive number of seconds"
        ))
        .into());
    }
    // Validates the flags; the timing is measured at the controller later.
    args.label.mode(0, 0.0)?;
    let label = match args.label.label {
        LabelKind::Stationary => CollectLabel::Stationary,
        LabelKind::Interpolated => CollectLabel::Interpolated {
            max_sigma_deg: args.label.max_sigma_deg,
        },
    };
    let cfg = args.devices.apply(&ctx.config);
    let model = arm_setup::arm_model(&cfg)?;
    let settings = arm_setup::driver_settings(&cfg);
    // The simulated controller lives as long as the driver talking to it.
    let (transport, sim) = if args.sim {
        let mut s = arm_setup::sim_settings(&cfg)?;
        s.start_homed = true;
        s.start_limp = false;
        s.start_in_aci = false;
        let (controller, slave) = SimController::pair(s, Some(arm_setup::world(&cfg)))?;
        tracing::info!(
            pty = slave.name().unwrap_or_default(),
            "simulated controller"
        );
        let timeout = arm_setup::line_settings(&cfg, "").write_timeout;
        (SerialTransport::from_port(slave, timeout), Some(controller))
    } else {
        (
            SerialTransport::open(&arm_setup::line_settings(&cfg, &cfg.serial.port))?,
            None,
        )
    };
    let mut arm = CrsArm::new(transport, model, settings);
    let info = arm.connect().context("connecting to the controller")?;
    if info.state != State::Idle {
        return Err(BadInput(format!(
            "the controller is {:?}: home the arm first (`visroad arm home`)",
            info.state
        ))
        .into());
    }
    let opts = CollectOptions {
        targets: targets(
            &cfg,
            args.configs,
            args.seed.unwrap_or(cfg.seeds.dataset),
            &info.position.joints_deg,
        ),
        hold: Duration::from_secs_f64(hold),
        label,
        overwrite: args.force,
        max_label_gap_ns: 1_000_000_000,
    };
    let (cams, source, fps): ([CaptureThread; 2], &str, f64) = match &sim {
        Some(controller) => {
            let renderer = Arc::new(Renderer::new(&cfg));
            let handle = controller.handle();
            let joints: JointsNow = Arc::new(move || handle.joints_deg());
            let start = Instant::now();
            let open = |c: usize| {
                let cam = SimCamera::new(
                    c,
                    renderer.clone(),
                    &cfg.arm,
                    cfg.sim.fps,
                    joints.clone(),
                    start,
                );
                CaptureThread::spawn(&format!("cam{c}"), 30, move || Ok(cam))
            };
            ([open(0)?, open(1)?], "sim", cfg.sim.fps)
        }
        None => (open_cameras(&cfg)?, "v4l2", cfg.capture.fps),
    };
    let bar = progress::bar(args.configs as u64, "collecting", ctx.quiet);
    let report = collect(
        &cfg,
        &ctx.config_text,
        source,
        fps,
        &args.out,
        &mut arm,
        cams,
        &opts,
        &|done| bar.set_position(done as u64),
    )
    .with_context(|| format!("collecting into {}", args.out.display()))?;
    bar.finish_and_clear();
    let e = &report.export;
    println!(
        "visited {} configurations; recorded {} + {} frames and {} W2 readings (latency {:.1} ms ± {:.1} ms) to {}",
        args.configs,
        report.frames[0],
        report.frames[1],
        report.readings,
        report.timing.latency_ns as f64 / 1e6,
        report.timing.uncertainty_ns as f64 / 1e6,
        report.recording.display()
    );
    println!(
        "wrote {} labelled pairs to {} ({} rejected by --label, {} outside the readings; {})",
        e.pairs,
        args.out.display(),
        e.rejected,
        e.unlabeled,
        e.pairing
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;
    use crate::config::{Config, ConfigSource, DEFAULT_TOML};
    use crate::dataset::Dataset;
    use crate::kinematics::forward;
    use crate::sim::Scratch;

    /// Runs a short simulated collection, returning the dataset folder, what
    /// each camera's frame `seq` really showed, and the export report.
    fn run(
        label: CollectLabel,
        dir: &std::path::Path,
    ) -> (
        Config,
        Vec<Vec<Vec<f64>>>,
        crate::record::export::ExportReport,
    ) {
        let text = DEFAULT_TOML
            .replace("width = 640", "width = 220")
            .replace("height = 480", "height = 165");
        let cfg = Config::from_toml(&text, ConfigSource::Embedded).unwrap();
        let mut s = arm_setup::sim_settings(&cfg).unwrap();
        s.start_homed = true;
        let (controller, slave) = SimController::pair(s, Some(arm_setup::world(&cfg))).unwrap();
        let transport = SerialTransport::from_port(slave, Duration::from_secs(1));
        let mut arm = CrsArm::new(
            transport,
            arm_setup::arm_model(&cfg).unwrap(),
            arm_setup::driver_settings(&cfg),
        );
        let info = arm.connect().unwrap();
        let renderer = Arc::new(Renderer::new(&cfg));
        let truth: Vec<Arc<Mutex<Vec<Vec<f64>>>>> = (0..2).map(|_| Arc::default()).collect();
        let start = Instant::now();
        let cams = [0, 1].map(|c| {
            let (handle, log) = (controller.handle(), truth[c].clone());
            let joints: JointsNow = Arc::new(move || {
                let q = handle.joints_deg();
                log.lock().unwrap().push(q.clone());
                q
            });
            let cam = SimCamera::new(c, renderer.clone(), &cfg.arm, cfg.sim.fps, joints, start);
            CaptureThread::spawn("cam", 30, move || Ok(cam)).unwrap()
        });
        let opts = CollectOptions {
            targets: targets(&cfg, 3, 7, &info.position.joints_deg),
            hold: Duration::from_millis(400),
            label,
            overwrite: false,
            max_label_gap_ns: 1_000_000_000,
        };
        let report = collect(
            &cfg,
            &text,
            "sim",
            cfg.sim.fps,
            dir,
            &mut arm,
            cams,
            &opts,
            &|_| {},
        )
        .unwrap();
        let truth = truth.iter().map(|t| t.lock().unwrap().clone()).collect();
        (cfg, truth, report.export)
    }

    fn errors(
        cfg: &Config,
        truth: &[Vec<Vec<f64>>],
        dir: &std::path::Path,
        report: &crate::record::export::ExportReport,
    ) -> Vec<f64> {
        let ds = Dataset::open(dir, cfg).unwrap();
        assert_eq!(ds.len(), report.pairs);
        let renderer = Renderer::new(cfg);
        report
            .exported
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut worst: f64 = 0.0;
                for cam in 0..2 {
                    let q = &truth[cam][p.seq[cam] as usize];
                    for (j, &i) in cfg.arm.learned.iter().enumerate() {
                        worst = worst.max((ds.angles(k)[j] - q[i]).abs());
                    }
                    // The frame is the simulator's render of the true state.
                    if k % 7 == 0 {
                        let caps = forward(&cfg.arm, q).capsules(&cfg.arm.radii_m);
                        let n = 220 * 165;
                        let (mut img, mut mask) = (vec![0; n], vec![0; n]);
                        renderer.render_view_into(
                            cam,
                            Some(&caps),
                            p.seq[cam],
                            &mut img,
                            &mut mask,
                            &mut Scratch::default(),
                        );
                        assert_eq!(ds.frame(cam, k).unwrap().pixels(), img.as_slice());
                    }
                }
                worst
            })
            .collect()
    }

    #[test]
    fn stationary_labels_match_the_true_angles_within_a_tenth_of_a_degree() {
        let tmp = tempfile::tempdir().unwrap();
        let (cfg, truth, report) = run(CollectLabel::Stationary, tmp.path());
        assert!(report.pairs >= 20, "{} pairs", report.pairs);
        let e = errors(&cfg, &truth, tmp.path(), &report);
        let worst = e.iter().copied().fold(0.0, f64::max);
        assert!(worst <= 0.1, "worst stationary label error {worst} deg");
        assert!(tmp.path().join("recording.mcap").is_file());
    }

    #[test]
    fn interpolated_labels_match_within_half_a_degree_for_95_percent() {
        let tmp = tempfile::tempdir().unwrap();
        let (cfg, truth, report) = run(
            CollectLabel::Interpolated { max_sigma_deg: 0.3 },
            tmp.path(),
        );
        let e = errors(&cfg, &truth, tmp.path(), &report);
        let moving = report
            .exported
            .iter()
            .filter(|p| p.sigma_deg.iter().any(|&s| s > 0.0))
            .count();
        let within = e.iter().filter(|&&x| x <= 0.5).count();
        assert!(moving > 10, "{moving} pairs taken while moving");
        assert!(
            within as f64 >= 0.95 * e.len() as f64,
            "{within} of {} within 0.5 deg",
            e.len()
        );
        assert!(
            tmp.path()
                .join(crate::record::export::LABELS_SIGMA_CSV)
                .is_file()
        );
    }
}
