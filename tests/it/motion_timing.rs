//! One motion model: the waypoint arrival times the planner predicts
//! (`plan::timing`, the synchronised profile of `visroad_crs::motion` plus
//! the driver's polling) against the simulated controller executing the
//! same waypoints through the real driver on a pseudo-terminal.

use std::time::Instant;

use visroad::config::Config;
use visroad::plan::{Sampling, timing::waypoints};
use visroad::rig::crs::{execution_model, sim_arm};
use visroad_crs::{Arm, Progress, Waypoint};

#[test]
fn predicted_waypoint_times_match_the_simulated_controller_within_10_percent() {
    let cfg = Config::embedded().unwrap();
    let (mut arm, _sim) = sim_arm(&cfg).unwrap();
    arm.connect().unwrap();
    // A three-piece path in the learned joints, every joint moving, from
    // a pose the arm is first brought to untimed.
    let path: Vec<Vec<f64>> = vec![
        vec![-20.0, 0.0, -30.0],
        vec![10.0, 15.0, -50.0],
        vec![25.0, -5.0, -10.0],
        vec![-5.0, 10.0, -25.0],
    ];
    arm.move_to(&Waypoint::new(cfg.arm.full_joints(&path[0])))
        .unwrap();
    let model = execution_model(&cfg).unwrap();
    let planned = waypoints(&path, &Sampling::from_config(&cfg.plan), &model);
    assert!(planned.len() >= 10, "{} waypoints", planned.len());
    let targets: Vec<Waypoint> = planned
        .iter()
        .map(|w| Waypoint::new(cfg.arm.full_joints(&w.joints_deg)))
        .collect();
    let t0 = Instant::now();
    let mut reached = Vec::new();
    arm.stream(&targets, &mut |p: Progress| {
        if let Progress::Reached { index, .. } = p {
            reached.push((index, t0.elapsed().as_secs_f64()));
        }
    })
    .unwrap();
    assert_eq!(reached.len(), planned.len());
    for (&(index, actual), w) in reached.iter().zip(&planned) {
        let predicted = w.t_s;
        assert!(
            (actual - predicted).abs() <= 0.1 * predicted,
            "waypoint {index}: reached after {actual:.3} s, predicted {predicted:.3} s"
        );
    }
}
