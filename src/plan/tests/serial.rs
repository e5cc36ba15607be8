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
    let back = Roadmap::from_bytes(&bytes).unwrap();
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
    let corrupt = |b: &[u8]| match Roadmap::from_bytes(b) {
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
        let _ = Roadmap::from_bytes(&b);
    }
}
