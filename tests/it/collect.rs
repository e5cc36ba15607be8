//! `record::collect` on the simulator: what each exported pair's label says
//! against what the simulated arm really did, frame by frame. Here rather
//! than beside the code because it opens the simulated arm through `rig`,
//! a layer above `record`.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use visroad::config::{Config, ConfigSource, DEFAULT_TOML};
use visroad::dataset::Dataset;
use visroad::kinematics::forward;
use visroad::record::collect::{CollectLabel, CollectOptions, Tour, collect};
use visroad::sim::camera::JointsNow;
use visroad::sim::camera::SimCamera;
use visroad::sim::{Renderer, Scratch};
use visroad_camera::{CaptureThread, Picture};
use visroad_crs::Arm;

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
