//! The roadmap's bytes: a round trip plans identically, and damaged bytes
//! are refused with a reason, never a panic.

use super::fixtures::{config, model, random_configs, roadmap};
use crate::config::GraphKind;
use crate::plan::{Obstacles, Planner, Roadmap, RoadmapError};

#[test]
fn round_trip_plans_identically() {
    let cfg = config(300);
    let rm = roadmap(&cfg, &random_configs(&cfg, 300, 6));
    let bytes = rm.to_bytes();
    let back = Roadmap::from_bytes(&bytes, &cfg.arm.file_angle_bounds()).unwrap();
    assert_eq!(back.to_bytes(), bytes);
    assert_eq!(back.len(), 300);
    assert!(back.checked_for(&cfg.arm));
    let p1 = Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let p2 = Planner::new(
        &back,
        &cfg.arm,
        &cfg.plan,
        Obstacles::default(),
        model(&cfg),
    )
    .unwrap();
    for (i, q) in random_configs(&cfg, 20, 7).chunks(2).enumerate() {
        let graph = if i % 2 == 0 {
            GraphKind::Knn
        } else {
            GraphKind::Report
        };
        assert_eq!(p1.plan(&q[0], &q[1], graph), p2.plan(&q[0], &q[1], graph));
    }
}

#[test]
fn damaged_bytes_are_refused_with_a_reason() {
    let cfg = config(100);
    let bytes = roadmap(&cfg, &random_configs(&cfg, 100, 8)).to_bytes();
    let corrupt = |b: &[u8]| match Roadmap::from_bytes(b, &cfg.arm.file_angle_bounds()) {
        Err(RoadmapError::Corrupt(msg)) => msg,
        other => panic!("accepted damaged bytes: {other:?}"),
    };
    for cut in [0, 3, 8, 20, bytes.len() / 2, bytes.len() - 1] {
        assert!(corrupt(&bytes[..cut]).contains("truncated"), "cut at {cut}");
    }
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(corrupt(&b).contains("magic"));
    let mut b = bytes.clone();
    b[4] = 9;
    assert!(corrupt(&b).contains("version 9"));
    let mut b = bytes.clone();
    b.push(0);
    assert!(corrupt(&b).contains("unexpected bytes"));
    // The last assignment names a cluster that does not exist.
    let mut b = bytes.clone();
    let at = b.len() - 4;
    b[at..].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(corrupt(&b).contains("cluster"));
    // Flipping any single byte never panics.
    for i in (0..bytes.len()).step_by(7) {
        let mut b = bytes.clone();
        b[i] ^= 0xA5;
        let _ = Roadmap::from_bytes(&b, &cfg.arm.file_angle_bounds());
    }
}

/// Byte offsets in a roadmap of `dim` joints: after the magic, version,
/// counts and weights come the two steps, the fingerprint, then the nodes.
fn steps_at(dim: usize) -> usize {
    16 + 8 * dim
}

#[test]
fn stored_angles_counts_and_steps_outside_the_configured_limits_are_refused_naming_the_field() {
    let cfg = config(100);
    let bounds = cfg.arm.file_angle_bounds();
    let dim = bounds.len();
    let bytes = roadmap(&cfg, &random_configs(&cfg, 100, 8)).to_bytes();
    let corrupt = |b: &[u8]| match Roadmap::from_bytes(b, &bounds) {
        Err(RoadmapError::Corrupt(msg)) => msg,
        other => panic!("accepted: {other:?}"),
    };
    let put = |at: usize, v: f64| {
        let mut b = bytes.clone();
        b[at..at + 8].copy_from_slice(&v.to_le_bytes());
        b
    };
    // A node angle that would make the k-means total infinite.
    let node0 = steps_at(dim) + 24;
    let msg = corrupt(&put(node0 + 8, 1e200));
    assert!(
        msg.starts_with("node 0: joint 1 = 1e200 deg lies outside"),
        "{msg}"
    );
    // A max step that would explode every path into billions of waypoints.
    let msg = corrupt(&put(steps_at(dim) + 8, 1e-9));
    assert!(
        msg.contains("max step 1e-9 lies outside") && msg.contains("plan.max_step_deg"),
        "{msg}"
    );
    let msg = corrupt(&put(steps_at(dim), 0.0));
    assert!(msg.contains("plan.check_step_deg"), "{msg}");
    let msg = corrupt(&put(16, 1e300));
    assert!(msg.contains("plan.joint_weights"), "{msg}");
    // A roadmap for an arm that learns another number of joints.
    let other: Vec<[f64; 2]> = bounds[..dim - 1].to_vec();
    assert!(matches!(
        Roadmap::from_bytes(&bytes, &other),
        Err(RoadmapError::Corrupt(m)) if m.contains("an arm that learns 2 joints")
    ));
    // An edge count beyond what plan.neighbours allows is refused before
    // the edges are read.
    let n = 100;
    let edges_at = node0 + n * dim * 8 + n;
    let mut b = bytes.clone();
    b[edges_at..edges_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let msg = corrupt(&b);
    assert!(
        msg.contains("edge count") && msg.contains("plan.neighbours"),
        "{msg}"
    );
}
