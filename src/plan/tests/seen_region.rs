//! Plans that stay where the cameras have seen the arm: on a roadmap over
//! a simulated training sequence (the frames `dataset synth` renders), a
//! straight move that leaves the filmed region becomes a detour through
//! it that follows the searched roadmap path (no shortcut along the rim of
//! the seen region), a move along one filmed stretch stays straight, and a
//! goal nobody filmed is refused unless asked for.

use super::fixtures::model;
use crate::config::{Config, GraphKind};
use crate::dataset::synth::{Mode, SynthSpec, plan_angles};
use crate::imageio::FileFormat;
use crate::plan::shortcut::deviation;
use crate::plan::{Obstacles, Plan, PlanError, Planner, ReportPoints, Roadmap, Sampling};

/// Frames of the training sequence.
const FRAMES: usize = 1500;

fn sequence() -> (Config, Vec<Vec<f64>>, usize) {
    let mut cfg = Config::embedded().unwrap();
    cfg.plan.clusters = FRAMES / 5;
    let spec = SynthSpec {
        n: FRAMES,
        mode: Mode::Sequence,
        seed: cfg.seeds.dataset,
        configurations: None,
        frames: FileFormat::Png,
    };
    let (angles, segments) = plan_angles(&cfg, &spec);
    (cfg, angles, segments)
}

fn roadmap(cfg: &Config, nodes: &[Vec<f64>]) -> Roadmap {
    Roadmap::build(
        &cfg.arm,
        &cfg.plan,
        cfg.seeds.kmeans,
        nodes,
        ReportPoints::Joints,
    )
    .unwrap()
    .0
}

/// Every waypoint (and the start) within the seen radius of a node.
fn assert_seen(rm: &Roadmap, radius: f64, start: &[f64], plan: &Plan) {
    assert!(rm.node_distance(start) <= radius);
    for (k, w) in plan.waypoints.iter().enumerate() {
        let d = rm.node_distance(&w.joints_deg);
        assert!(d <= radius + 1e-9, "waypoint {k} lies {d}° from a node");
    }
}

/// Every move of the plan keeps within `plan.shortcut_deviation_deg` of the
/// stretch of the searched path (start, nodes, goal) it replaces.
fn assert_follows_the_search(cfg: &Config, rm: &Roadmap, start: &[f64], plan: &Plan) {
    let mut searched = vec![start.to_vec()];
    searched.extend(plan.nodes.iter().map(|&i| rm.node(i).to_vec()));
    searched.extend(plan.path.last().cloned());
    let scaled: Vec<Vec<f64>> = searched.iter().map(|q| rm.scaled_point(q)).collect();
    let mut i = 0;
    for q in &plan.path[1..] {
        let j = i + 1 + searched[i + 1..].iter().position(|s| s == q).unwrap();
        let d = deviation(&scaled[i..=j]);
        let limit = cfg.plan.shortcut_deviation_deg;
        assert!(
            d <= limit + 1e-9,
            "the move {i} → {j} strays {d}° from the search"
        );
        i = j;
    }
    // The goal may repeat the last node (a training frame is both).
    assert_eq!(searched[i], searched[searched.len() - 1]);
}

#[test]
fn a_straight_move_across_an_unseen_region_becomes_a_detour_through_the_seen_one() {
    let (cfg, angles, _) = sequence();
    let rm = roadmap(&cfg, &angles);
    let radius = cfg.plan.seen_radius_deg;
    let planner =
        Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let seen = planner.seen();
    let sampling = Sampling::from_config(&cfg.plan);
    // Pairs of frames whose straight move leaves the seen region.
    let pairs: Vec<(usize, usize)> = (0..FRAMES)
        .step_by(37)
        .flat_map(|i| (0..FRAMES).step_by(53).map(move |j| (i, j)))
        .filter(|&(i, j)| {
            let d = seen.max_distance(&[angles[i].clone(), angles[j].clone()], &sampling);
            i != j && d > radius
        })
        .take(12)
        .collect();
    assert_eq!(pairs.len(), 12, "the sequence has unseen gaps");
    for graph in [GraphKind::Knn, GraphKind::Report] {
        let mut planned = 0;
        for &(i, j) in &pairs {
            let (a, b) = (&angles[i], &angles[j]);
            let plan = match planner.plan(a, b, graph) {
                Ok(p) => p,
                // The report graph's long hops may find no seen way round.
                Err(PlanError::RepairLimit(_)) if graph == GraphKind::Report => continue,
                Err(e) => panic!("{graph:?} {i} → {j}: {e}"),
            };
            planned += 1;
            assert_seen(&rm, radius, a, &plan);
            assert_follows_the_search(&cfg, &rm, a, &plan);
            let m = planner.metrics(&plan);
            assert!(m.max_node_distance_deg <= radius + 1e-9);
            assert!(
                plan.length_deg > m.straight_deg + 1e-6,
                "{graph:?} {i} → {j}: {} vs straight {}",
                plan.length_deg,
                m.straight_deg
            );
            assert!(plan.path.len() >= 3);
        }
        assert!(planned >= 6, "{graph:?}: {planned} of 12 planned");
    }
}

#[test]
fn a_move_along_one_filmed_stretch_stays_short() {
    let (cfg, angles, segments) = sequence();
    let rm = roadmap(&cfg, &angles);
    let planner =
        Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let mut checked = 0;
    // From a quarter into a segment to three quarters: one straight
    // stretch of the tour, filmed frame by frame (segment c is frames
    // c n / segments .. (c + 1) n / segments, as `dataset synth` splits them).
    for seg in (0..segments).step_by(5) {
        let (first, end) = (seg * FRAMES / segments, (seg + 1) * FRAMES / segments);
        let len = end - first;
        let (i, j) = (first + len / 4, first + 3 * len / 4);
        let (a, b) = (&angles[i], &angles[j]);
        let straight = rm.distance(a, b);
        if straight < 5.0 {
            continue;
        }
        let plan = planner.plan(a, b, GraphKind::Knn).unwrap();
        assert_seen(&rm, cfg.plan.seen_radius_deg, a, &plan);
        assert_follows_the_search(&cfg, &rm, a, &plan);
        assert!(
            plan.length_deg <= 1.2 * straight,
            "segment {seg}: {} vs straight {straight}",
            plan.length_deg
        );
        checked += 1;
    }
    assert!(checked >= 5, "{checked} stretches checked");
}

#[test]
fn an_unseen_goal_is_refused_unless_allowed() {
    let (cfg, angles, _) = sequence();
    let rm = roadmap(&cfg, &angles);
    let planner =
        Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    // The free configuration farthest from every node, of a coarse grid.
    let mut far = (0.0, vec![]);
    for w in (-60..=60).step_by(10) {
        for s in (-40..=40).step_by(10) {
            for e in (-80..=20).step_by(10) {
                let q = vec![w as f64, s as f64, e as f64];
                let d = rm.node_distance(&q);
                if d > far.0 && planner.point_blocker(&q).is_none() {
                    far = (d, q);
                }
            }
        }
    }
    let (d, goal) = far;
    assert!(d > cfg.plan.seen_radius_deg, "{d}");
    let start = &angles[100];
    let err = planner.plan(start, &goal, GraphKind::Knn).unwrap_err();
    assert!(matches!(err, PlanError::Unseen { .. }), "{err}");
    assert!(err.to_string().contains("plan.seen_radius_deg"), "{err}");
    // Asked for, it is planned: seen up to the final approach.
    let planner = planner.allow_unseen_goal(true);
    let plan = planner.plan(start, &goal, GraphKind::Knn).unwrap();
    assert_eq!(plan.waypoints.last().unwrap().joints_deg, goal);
    let m = planner.metrics(&plan);
    assert!(m.max_node_distance_deg >= d - 1e-9);
}
