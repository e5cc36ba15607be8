//! `visroad collect`: drives the arm through random configurations inside
//! the learned ranges and records both cameras, then writes a dataset
//! labelled from the controller's own `W2` readings. With `--sim`, the
//! simulated controller runs on a pseudo-terminal (paced at the baud rate)
//! and the cameras are the simulator rendering its joint state.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::Args;
use visroad_crs::Arm;

use super::dataset::{LabelArgs, LabelKind};
use super::devices::DeviceArgs;
use super::exit::BadInput;
use super::{Context, progress};
use visroad::config::seconds;
use visroad::record::collect::{CollectLabel, CollectOptions, Tour, collect};
use visroad::record::export::LabelMode;
use visroad::rig::cameras::QUEUE_FRAMES;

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
    #[arg(long, value_name = "S", value_parser = |s: &str| seconds::HOLD.parse(s))]
    hold: Option<Duration>,
    /// Seed of the configurations [default: seeds.dataset].
    #[arg(long)]
    seed: Option<u64>,
    /// The simulated controller (on a pseudo-terminal, paced at the baud
    /// rate) and cameras instead of hardware. Needs nothing but the binary.
    #[arg(long, conflicts_with_all = ["cam0", "cam1", "port"])]
    sim: bool,
    /// Replace a dataset or recording already in --out.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    devices: DeviceArgs,
}

pub fn run(ctx: &Context, args: CollectArgs) -> anyhow::Result<()> {
    if args.configs == 0 || args.configs > 100_000 {
        return Err(BadInput(format!("--configs {}: expected 1 to 100000", args.configs)).into());
    }
    let hold = args
        .hold
        .unwrap_or(seconds::from_validated(ctx.config.dataset.dwell_s.max(0.5)));
    // The timing and the stillness tolerance are the controller's, known later.
    let label = match args.label.mode(LabelKind::Stationary, 0, 0.0)? {
        LabelMode::Stationary { .. } => CollectLabel::Stationary,
        LabelMode::Interpolated { max_sigma_deg, .. } => {
            CollectLabel::Interpolated { max_sigma_deg }
        }
    };
    let cfg = args.devices.apply(&ctx.config);
    // The simulated controller lives as long as the driver talking to it.
    let (mut arm, sim) = visroad::rig::open_arm(&cfg, args.sim)?;
    let info = arm.connect().context("connecting to the controller")?;
    let at = if args.sim {
        "the simulated controller"
    } else {
        &cfg.serial.port
    };
    visroad::rig::require_idle(&info, at)?;
    let opts = CollectOptions {
        targets: Tour::new(
            &cfg,
            args.seed.unwrap_or(cfg.seeds.dataset),
            &info.position.joints_deg,
        )
        .take(args.configs)
        .collect(),
        hold,
        label,
        overwrite: args.force,
        max_label_gap_ns: 1_000_000_000,
    };
    let (cams, source, fps) = visroad::rig::cameras(&cfg, sim.as_ref(), QUEUE_FRAMES)?;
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
    use std::sync::{Arc, Mutex};
    use std::time::Instant;

    use super::*;
    use visroad::config::{Config, ConfigSource, DEFAULT_TOML};
    use visroad::dataset::Dataset;
    use visroad::kinematics::forward;
    use visroad::sim::camera::JointsNow;
    use visroad::sim::camera::SimCamera;
    use visroad::sim::{Renderer, Scratch};
    use visroad_camera::{CaptureThread, Picture};

    /// Runs a short simulated collection, returning the dataset folder, what
    /// each camera's frame `seq` really showed, and the export report.
    fn run(
        label: CollectLabel,
        dir: &std::path::Path,
    ) -> (
        Config,
        Vec<Vec<Vec<f64>>>,
        visroad::record::export::ExportReport,
    ) {
        let text = DEFAULT_TOML
            .replace("width = 640", "width = 220")
            .replace("height = 480", "height = 165");
        let cfg = Config::from_toml(&text, ConfigSource::Embedded).unwrap();
        let (mut arm, controller) = visroad::rig::crs::sim_arm(&cfg).unwrap();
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
            targets: Tour::new(&cfg, 7, &info.position.joints_deg)
                .take(3)
                .collect(),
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
        report: &visroad::record::export::ExportReport,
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
                        let (mut rgb, mut mask) = (vec![0; 3 * n], vec![0; n]);
                        renderer.render_view_into(
                            cam,
                            Some(&caps),
                            p.seq[cam],
                            &mut rgb,
                            &mut mask,
                            &mut Scratch::default(),
                        );
                        let rendered = visroad_camera::Frame {
                            seq: p.seq[cam],
                            t_ns: 0,
                            format: visroad_camera::PixelFormat::Rgb8,
                            width: 220,
                            height: 165,
                            data: rgb,
                        };
                        // Exported in colour, pixel for pixel.
                        let want = visroad::vision::to_picture(&rendered).unwrap();
                        assert!(matches!(want, Picture::Rgb(_)));
                        assert_eq!(ds.picture(cam, k).unwrap(), want);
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
                .join(visroad::record::export::LABELS_SIGMA_CSV)
                .is_file()
        );
    }
}
