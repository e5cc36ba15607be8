//! Live obstacles with no box in the scene: the shared model's arm held
//! still between filmed configurations (several degrees from every
//! roadmap node), rendered and segmented as the daemon's estimator does,
//! leaves no held obstacle. The same poses with the nodes' silhouettes
//! dilated by the fixed margin alone do leave one, so these poses are ones
//! where the arm's image shift from its nodes matters (the false positives
//! of docs/results/obstacles.md).

use visroad::config::Config;
use visroad::daemon::estimator::front_end;
use visroad::daemon::goal_input::arm_at;
use visroad::daemon::run::load_model;
use visroad::kinematics::forward;
use visroad::plan::live::{
    LiveSettings, ObstacleWatch, foreground_cells, nodes_silhouette, unexplained,
};
use visroad::sim::{Renderer, Scratch};
use visroad_camera::{Frame, PixelFormat};

use crate::common::sim_daemon::{model, unseen_configuration};

/// Poses tried, each held for this many pairs (30 fps: longer than
/// `daemon.obstacle_persist_s`).
const POSES: usize = 12;
const PAIRS_PER_POSE: u64 = 15;
const PERIOD_NS: u64 = 33_333_333;

#[test]
fn the_arm_held_between_filmed_configurations_is_no_obstacle() {
    let cfg = Config::embedded().unwrap();
    let planning = load_model(&model().1).unwrap();
    let (mcfg, rm, sil) = (
        &planning.model_cfg,
        &planning.roadmap,
        &planning.model.silhouettes,
    );
    let s = LiveSettings::from_config(&cfg);
    // Between consecutive training configurations, away from the nodes.
    let poses: Vec<Vec<f64>> = (0..)
        .map(|seed| unseen_configuration(&cfg, seed))
        .filter(|q| (4.0..12.0).contains(&rm.node_distance(q)))
        .take(POSES)
        .collect();
    let renderer = Renderer::new(mcfg);
    let mut scratch = Scratch::default();
    let mut fe = front_end(&planning.model, mcfg).unwrap();
    let (mut watch, mut fixed_watch) =
        (ObstacleWatch::new(s.clone()), ObstacleWatch::new(s.clone()));
    let (mut held_pairs, mut fixed_held_pairs) = (0, 0);
    let mut k = 0u64;
    for pose in &poses {
        let caps = forward(&mcfg.arm, &mcfg.arm.full_joints(pose)).capsules(&mcfg.arm.radii_m);
        let arm = arm_at(&cfg, &planning, pose).unwrap();
        let near = rm.nodes_near(pose, s.arm_radius_deg, s.arm_nodes);
        let fixed = nodes_silhouette(sil, &near, [s.arm_margin_cells; 2]);
        for _ in 0..PAIRS_PER_POSE {
            let frames = [0, 1].map(|c| {
                let cam = renderer.camera(c);
                Frame {
                    seq: k,
                    t_ns: k * PERIOD_NS,
                    format: PixelFormat::Rgb8,
                    width: cam.width,
                    height: cam.height,
                    data: renderer.render_view(c, Some(&caps), k, &mut scratch),
                }
            });
            fe.features_of_frames([&frames[0], &frames[1]]).unwrap();
            fe.learn().unwrap();
            let [f0, f1] = fe.last_downscaled();
            let fg = foreground_cells(
                [f0, f1],
                sil.width,
                sil.height,
                mcfg.learn.silhouette_min_fill,
            );
            watch.observe(k * PERIOD_NS, unexplained(&fg, &arm));
            fixed_watch.observe(k * PERIOD_NS, unexplained(&fg, &fixed));
            held_pairs += watch.obstacle().is_some() as usize;
            fixed_held_pairs += fixed_watch.obstacle().is_some() as usize;
            k += 1;
        }
    }
    eprintln!(
        "{} pairs at {POSES} poses: an obstacle held in {held_pairs} (fixed margin: {fixed_held_pairs})",
        k
    );
    assert_eq!(
        held_pairs, 0,
        "the arm's own silhouette left cells unexplained that persisted"
    );
    assert!(
        fixed_held_pairs > 0,
        "the poses do not test the image shift: a fixed margin explains the arm there"
    );
}
