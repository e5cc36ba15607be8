//! The report graph over image vectors (`plan.report_space = "image"`): its
//! clusters follow the vectors, not the angles; the space survives the
//! roadmap's bytes; a version-1 roadmap (before the space was stored) reads
//! as joints; vectors that do not fit the nodes are refused.

use super::fixtures::{config, model, random_configs, roadmap};
use crate::config::{GraphKind, ReportSpace};
use crate::plan::{Obstacles, Planner, ReportPoints, Roadmap, RoadmapError};

/// One 1-D vector per node: even nodes near 0, odd ones near 100, so two
/// clusters in image space are exactly the even and the odd nodes.
fn parity_vectors(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (i % 2) as f64 * 100.0 + i as f64 * 1e-3)
        .collect()
}

fn image_roadmap(n: usize, clusters: usize) -> (crate::config::Config, Roadmap) {
    let mut cfg = config(n);
    cfg.plan.clusters = clusters;
    let configs = random_configs(&cfg, n, 11);
    let vectors = parity_vectors(n);
    let image = ReportPoints::Image {
        vectors: &vectors,
        dim: 1,
    };
    let rm = Roadmap::build(&cfg.arm, &cfg.plan, cfg.seeds.kmeans, &configs, image)
        .unwrap()
        .0;
    (cfg, rm)
}

/// Whether the report graph's clusters are exactly the even and the odd nodes.
fn split_by_parity(rm: &Roadmap) -> bool {
    let rg = rm.report();
    rg.clusters() == 2
        && (0..rm.len() as u32).all(|i| rg.cluster_of(i) == rg.cluster_of(i % 2))
        && rg.cluster_of(0) != rg.cluster_of(1)
}

#[test]
fn image_space_clusters_follow_the_vectors_and_joint_space_the_angles() {
    let (mut cfg, rm) = image_roadmap(200, 2);
    assert_eq!(rm.report_space(), ReportSpace::Image);
    assert_eq!(rm.report().dim(), 1);
    assert!(split_by_parity(&rm));
    cfg.plan.clusters = 2;
    let joints = roadmap(&cfg, &random_configs(&cfg, 200, 11));
    assert_eq!(joints.report_space(), ReportSpace::Joints);
    assert_eq!(joints.report().dim(), 3);
    assert!(!split_by_parity(&joints));
}

#[test]
fn the_space_survives_the_bytes_and_plans_identically() {
    let (cfg, rm) = image_roadmap(300, 60);
    let bytes = rm.to_bytes();
    let back = Roadmap::from_bytes(&bytes, &cfg.arm.file_angle_bounds()).unwrap();
    assert_eq!(back.report_space(), ReportSpace::Image);
    assert_eq!(back.to_bytes(), bytes);
    let planner = |r| Planner::new(r, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg));
    let (p1, p2) = (planner(&rm).unwrap(), planner(&back).unwrap());
    for q in random_configs(&cfg, 10, 12).chunks(2) {
        let plan = p1.plan(&q[0], &q[1], GraphKind::Report);
        assert_eq!(plan, p2.plan(&q[0], &q[1], GraphKind::Report));
    }
}

#[test]
fn a_version_1_roadmap_reads_as_joint_space() {
    let cfg = config(100);
    let rm = roadmap(&cfg, &random_configs(&cfg, 100, 8));
    let v2 = rm.to_bytes();
    // Version 1 lacks the space byte and the dimension after the cluster count.
    let (n, k, d) = (rm.len(), rm.report().clusters(), rm.dim());
    let at = v2.len() - n * 4 - k * d * 8 - 5;
    assert_eq!(v2[at], 0, "joint space");
    let mut v1 = v2.clone();
    v1.drain(at..at + 5);
    v1[4..8].copy_from_slice(&1u32.to_le_bytes());
    let back = Roadmap::from_bytes(&v1, &cfg.arm.file_angle_bounds()).unwrap();
    assert_eq!(back.report_space(), ReportSpace::Joints);
    assert_eq!(back.to_bytes(), v2);
    // A space byte that is neither.
    let mut bad = v2.clone();
    bad[at] = 2;
    assert!(matches!(
        Roadmap::from_bytes(&bad, &cfg.arm.file_angle_bounds()),
        Err(RoadmapError::Corrupt(m)) if m.contains("report space 2")
    ));
}

#[test]
fn image_vectors_that_do_not_fit_the_nodes_are_refused() {
    let cfg = config(50);
    let configs = random_configs(&cfg, 50, 3);
    let build = |vectors: &[f64], dim| {
        Roadmap::build(
            &cfg.arm,
            &cfg.plan,
            1,
            &configs,
            ReportPoints::Image { vectors, dim },
        )
        .map(|_| ())
    };
    let err = |r: Result<(), RoadmapError>| match r {
        Err(RoadmapError::ReportVectors(m)) => m,
        other => panic!("accepted: {other:?}"),
    };
    assert!(err(build(&parity_vectors(49), 1)).contains("49 coordinates for 50 nodes"));
    let mut v = parity_vectors(50);
    v[7] = f64::NAN;
    assert!(err(build(&v, 1)).contains("vector 7"));
    assert!(err(build(&[], 0)).contains("0 coordinates each"));
    assert!(build(&parity_vectors(50), 1).is_ok());
}
