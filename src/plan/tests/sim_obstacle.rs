//! A box in the simulated scene, seen by both cameras: its silhouettes come
//! from renders of the scene with and without it (no arm), the nodes'
//! silhouettes from the simulator's exact arm masks. The ground truth is
//! the capsules-against-box test of the arm model.

use super::fixtures::model;
use crate::config::{Config, GraphKind};
use crate::kinematics::collision::touches_box;
use crate::plan::simulated::{EXAMPLE_BOX as BOX, node_silhouettes, obstacle_silhouettes};
use crate::plan::{
    Blocker, Endpoint, Obstacles, PlanError, Planner, ReportPoints, Roadmap, VisualInput,
    VisualObstacle,
};

/// Dilation for the grid below (10°, 7.5°, 7.5° apart). Between nodes the
/// planner judges a configuration by its nearest node's silhouette, which
/// may be up to sqrt(5² + 3.75² + 3.75²) ≈ 7.3° away: about 10 cm at the
/// tool, 10 cells.
const MARGIN_CELLS: u32 = 10;

fn grid() -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for w in 0..11 {
        for s in 0..9 {
            for e in 0..9 {
                out.push(vec![
                    -10.0 + 10.0 * w as f64,
                    -7.5 + 7.5 * s as f64,
                    7.5 * e as f64,
                ]);
            }
        }
    }
    out
}

#[test]
fn a_rendered_box_blocks_every_colliding_node_and_forces_a_detour() {
    let mut cfg = Config::embedded().unwrap();
    let nodes = grid();
    cfg.plan.clusters = nodes.len() / 5;
    cfg.plan.obstacle_margin_cells = MARGIN_CELLS;
    let (rm, _) = Roadmap::build(
        &cfg.arm,
        &cfg.plan,
        cfg.seeds.kmeans,
        &nodes,
        ReportPoints::Joints,
    )
    .unwrap();
    let silhouettes = node_silhouettes(&cfg, &nodes, cfg.learn.silhouette_min_fill);
    let box_masks = obstacle_silhouettes(&cfg, &[BOX]);
    assert!(
        box_masks.iter().all(|m| m.count() > 100),
        "the box is in both views"
    );
    let obstacle = VisualObstacle::new(box_masks, cfg.plan.obstacle_margin_cells);
    let visual = VisualInput {
        obstacle: &obstacle,
        silhouettes: &silhouettes,
    };
    let obstacles = Obstacles {
        keep_out: &[],
        visual: Some(visual),
    };
    let planner = Planner::new(&rm, &cfg.arm, &cfg.plan, obstacles, model(&cfg)).unwrap();
    let collides = |q: &[f64]| touches_box(&cfg.arm, &cfg.arm.full_joints(q), &BOX.aabb());

    // Every node whose geometry meets the box is blocked.
    let blocked: Vec<u32> = planner.blocked_nodes().iter().map(|&(i, _)| i).collect();
    let touching: Vec<u32> = (0..nodes.len() as u32)
        .filter(|&i| collides(&nodes[i as usize]))
        .collect();
    assert!(
        touching.len() >= 20,
        "only {} nodes touch the box",
        touching.len()
    );
    for i in &touching {
        assert!(
            blocked.contains(i),
            "node {i} {:?} touches the box but is not blocked",
            nodes[*i as usize]
        );
    }
    assert!(
        blocked.len() < nodes.len() / 3,
        "{} of {} nodes blocked: the test would say nothing",
        blocked.len(),
        nodes.len()
    );

    // The straight move sweeps through the box; the plan goes around it.
    let (start, goal) = ([-10.0, 45.0, 60.0], [85.0, 45.0, 60.0]);
    assert!(!collides(&start) && !collides(&goal));
    let straight_hits = (0..=95).any(|k| {
        let t = k as f64 / 95.0;
        let q: Vec<f64> = start
            .iter()
            .zip(&goal)
            .map(|(a, b)| a + (b - a) * t)
            .collect();
        collides(&q)
    });
    assert!(straight_hits, "the straight move must meet the box");
    assert_eq!(planner.move_blocker(&start, &goal), Some(Blocker::Obstacle));
    for graph in [GraphKind::Knn, GraphKind::Report] {
        let plan = planner
            .plan(&start, &goal, graph)
            .unwrap_or_else(|e| panic!("{graph:?}: {e}"));
        assert!(plan.path.len() >= 3, "{graph:?}: no detour");
        for w in &plan.waypoints {
            assert!(
                !collides(&w.joints_deg),
                "{graph:?}: waypoint {:?} meets the box",
                w.joints_deg
            );
        }
        assert_eq!(plan.waypoints.last().unwrap().joints_deg, goal);
    }

    // A goal inside the box is refused.
    let err = planner
        .plan(&start, &[30.0, 45.0, 60.0], GraphKind::Knn)
        .unwrap_err();
    assert_eq!(
        err,
        PlanError::Blocked {
            which: Endpoint::Goal,
            reason: Blocker::Obstacle
        }
    );
}
