//! The ROS 2 bridge of `visroad daemon --sim --ros2`, seen from a second DDS
//! participant: joint states arrive at 20 Hz or more and estimates as the
//! daemon makes them, a `JointTrajectory` goal is reached and an empty one
//! halts. Everything runs in
//! a network namespace whose only interface is a loopback, so no discovery
//! packet leaves the machine.

use std::time::{Duration, Instant};

use serde_json::Value;
use visroad_ros2::{Header, JointTrajectory, JointTrajectoryPoint, Ros2Client, Ros2Options};

use crate::common::bin_daemon::BinDaemon;
use crate::common::sim_daemon::{SHARED_MODEL_ENV, model, one_at_a_time, unseen_configuration};

#[path = "../../drivers/ros2/tests/support/netns.rs"]
mod netns;

const NAME: &str =
    "daemon_ros2::a_dds_subscriber_gets_joint_states_at_20_hz_and_a_goal_sent_over_dds_is_reached";
const GOAL_ENV: &str = "VISROAD_TEST_ROS2_GOAL";
/// How long the rates are measured.
const WINDOW: Duration = Duration::from_secs(5);

#[test]
fn a_dds_subscriber_gets_joint_states_at_20_hz_and_a_goal_sent_over_dds_is_reached() {
    if !netns::inside() {
        // The model, its data set (the start pose) and the goal come from
        // this process: the copy inside the namespace trains nothing.
        let _one = one_at_a_time();
        let cfg = visroad::config::Config::embedded().unwrap();
        let goal = unseen_configuration(&cfg, 22);
        let goal = goal
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(",");
        let dir = model().0.to_str().unwrap().to_string();
        netns::run_inside(NAME, &[(SHARED_MODEL_ENV, dir), (GOAL_ENV, goal)]);
        return;
    }
    let goal_deg: Vec<f64> = std::env::var(GOAL_ENV)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let d = BinDaemon::start_with("ros2", &model().1, &["--ros2"]);
    let client = Ros2Client::new(&Ros2Options {
        domain_id: d.cfg.ros2.domain_id,
        namespace: d.cfg.ros2.namespace.clone(),
        node_name: "visroad_test".into(),
    })
    .unwrap();
    let learned: Vec<String> = d
        .cfg
        .arm
        .learned
        .iter()
        .map(|&i| d.cfg.arm.joints[i].name.clone())
        .collect();

    // Discovery, then the rates over a window.
    let first = Instant::now() + Duration::from_secs(30);
    while client.take_estimate().unwrap().is_none() {
        assert!(Instant::now() < first, "no estimate within 30 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    let (mut estimates, mut readings) = (0usize, 0usize);
    let t0 = Instant::now();
    while t0.elapsed() < WINDOW {
        while let Some(e) = client.take_estimate().unwrap() {
            assert_eq!(e.name, learned);
            assert!(
                e.header.stamp.sec > 1_735_689_600,
                "stamped on the wall clock"
            );
            estimates += 1;
        }
        while let Some(r) = client.take_joint_states().unwrap() {
            assert_eq!(r.name.len(), d.cfg.arm.joints.len());
            readings += 1;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let (est_hz, js_hz) = (
        estimates as f64 / WINDOW.as_secs_f64(),
        readings as f64 / WINDOW.as_secs_f64(),
    );
    eprintln!("ros2: estimate {est_hz:.1} Hz, joint_states {js_hz:.1} Hz over {WINDOW:?}");
    // joint_states at ros2.joint_states_hz (30); estimates as fast as the
    // estimator runs, which on a loaded 2-core machine is 12 to 22 Hz.
    assert!(js_hz >= 20.0, "joint_states at {js_hz:.1} Hz");
    assert!(est_hz >= 5.0, "estimates at {est_hz:.1} Hz");

    // A goal: the learned joints in another order plus one the daemon
    // ignores, radians.
    let mut names = learned.clone();
    names.reverse();
    names.push("gripper".into());
    let mut positions: Vec<f64> = goal_deg.iter().rev().map(|d| d.to_radians()).collect();
    positions.push(0.0);
    let goal = JointTrajectory {
        header: Header::default(),
        joint_names: names,
        points: vec![JointTrajectoryPoint {
            positions,
            ..Default::default()
        }],
    };
    let ours = |v: &Value| {
        v["goal_deg"].as_array().is_some_and(|g| {
            g.len() == goal_deg.len()
                && g.iter()
                    .zip(&goal_deg)
                    .all(|(a, b)| (a.as_f64().unwrap() - b).abs() < 1e-6)
        })
    };
    let end = Instant::now() + Duration::from_secs(120);
    let mut sent: Option<Instant> = None;
    let mut events = Vec::new();
    let done = loop {
        assert!(Instant::now() < end, "no Done within 120 s: {events:?}");
        // Sent again only while nothing answered it (a goal published before
        // the daemon's reader matched ours is not delivered).
        if events.is_empty() && sent.is_none_or(|t| t.elapsed() > Duration::from_secs(3)) {
            client.publish_goal(goal.clone()).unwrap();
            sent = Some(Instant::now());
        }
        if let Some(text) = client.take_goal_status().unwrap() {
            let v: Value = serde_json::from_str(&text).unwrap();
            if ours(&v) {
                let event = v["event"].as_str().unwrap().to_string();
                assert!(
                    matches!(event.as_str(), "Accepted" | "Progress" | "Done"),
                    "{text}"
                );
                events.push(event.clone());
                if event == "Done" {
                    break v;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(events[0], "Accepted", "{events:?}");
    let at: Vec<f64> = done["position_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, g) in at.iter().zip(&goal_deg) {
        assert!((a - g).abs() < 2.0, "reached {at:?} for {goal_deg:?}");
    }

    // A trajectory without points halts.
    client
        .publish_goal(JointTrajectory {
            points: Vec::new(),
            ..goal.clone()
        })
        .unwrap();
    let end = Instant::now() + Duration::from_secs(20);
    loop {
        assert!(Instant::now() < end, "no answer to the halt");
        if let Some(text) = client.take_goal_status().unwrap() {
            let v: Value = serde_json::from_str(&text).unwrap();
            if v["event"] == "Halt" {
                assert_eq!(v["halted"], true, "{text}");
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(d.stop().success());
}
