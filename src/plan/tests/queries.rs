//! Queries on roadmaps of random free configurations: waypoint invariants,
//! keep-out detours, and every refusal with its reason.

use super::fixtures::{config, model, random_configs, roadmap};
use crate::config::{Config, GraphKind, KeepOutBox};
use crate::plan::shortcut::length;
use crate::plan::{Blocker, Endpoint, Obstacles, Plan, PlanError, Planner, Roadmap};

const GRAPHS: [GraphKind; 2] = [GraphKind::Knn, GraphKind::Report];

/// Everything a plan must satisfy, whatever the query.
fn assert_sound(
    cfg: &Config,
    rm: &Roadmap,
    planner: &Planner,
    start: &[f64],
    goal: &[f64],
    plan: &Plan,
) {
    let max = cfg.plan.max_step_deg;
    let limits: Vec<[f64; 2]> = cfg.arm.learned_joints().map(|j| j.limits_deg).collect();
    assert_eq!(plan.path.first().unwrap(), start);
    assert_eq!(plan.path.last().unwrap(), goal);
    assert_eq!(plan.waypoints.last().unwrap().joints_deg, goal);
    let mut prev = start;
    let mut t = 0.0;
    for w in &plan.waypoints {
        for (j, (&a, &b)) in prev.iter().zip(&w.joints_deg).enumerate() {
            assert!(
                (a - b).abs() <= max + 1e-9,
                "step {} on joint {j}",
                (a - b).abs()
            );
            assert!(b >= limits[j][0] && b <= limits[j][1], "joint {j} at {b}");
        }
        assert_eq!(planner.point_blocker(&w.joints_deg), None);
        assert!(w.t_s > t);
        t = w.t_s;
        prev = &w.joints_deg;
    }
    assert_eq!(plan.duration_s, t);
    for seg in plan.path.windows(2) {
        assert_eq!(planner.move_blocker(&seg[0], &seg[1]), None);
    }
    // Shortcutting never lengthens the searched path A, A1 … B1, B.
    let mut searched = vec![start.to_vec()];
    searched.extend(plan.nodes.iter().map(|&i| rm.node(i).to_vec()));
    searched.push(goal.to_vec());
    let d = |a: &[f64], b: &[f64]| rm.distance(a, b);
    assert!(plan.length_deg <= length(&searched, d) + 1e-9);
    assert!((plan.length_deg - length(&plan.path, d)).abs() < 1e-9);
    if plan.graph == GraphKind::Knn {
        for w in plan.nodes.windows(2) {
            assert!(
                rm.knn().neighbours(w[0]).any(|(v, _)| v == w[1]),
                "{w:?} not an edge"
            );
        }
    }
}

#[test]
fn every_waypoint_is_inside_limits_with_bounded_steps_on_both_graphs() {
    let cfg = config(600);
    let rm = roadmap(&cfg, &random_configs(&cfg, 600, 1));
    let planner =
        Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let ends = random_configs(&cfg, 120, 2);
    for graph in GRAPHS {
        for q in ends.chunks(2) {
            let plan = planner
                .plan(&q[0], &q[1], graph)
                .unwrap_or_else(|e| panic!("{graph:?} {q:?}: {e}"));
            assert_sound(&cfg, &rm, &planner, &q[0], &q[1], &plan);
        }
    }
}

fn wall(cfg: &mut Config, elbow_max: f64) {
    cfg.plan.keep_out = vec![KeepOutBox {
        min_deg: vec![-10.0, -90.0, -110.0],
        max_deg: vec![10.0, 90.0, elbow_max],
    }];
}

#[test]
fn a_keep_out_box_forces_a_detour_on_both_graphs() {
    let mut cfg = config(800);
    // Random nodes are no filmed tour to stay close to: shortcuts here are
    // judged by obstacles and the seen region alone.
    cfg.plan.shortcut_deviation_deg = 1e4;
    let rm = roadmap(&cfg, &random_configs(&cfg, 800, 3));
    let (start, goal) = ([-40.0, 0.0, -30.0], [40.0, 0.0, -30.0]);
    // Without the box the shortcut path is the straight move.
    let open = Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let direct = open.plan(&start, &goal, GraphKind::Knn).unwrap();
    assert_eq!(direct.path, vec![start.to_vec(), goal.to_vec()]);
    assert!((direct.length_deg - 80.0).abs() < 1e-9);

    // A wall across waist 0 below elbow 20: the arm must pass with the elbow raised.
    wall(&mut cfg, 20.0);
    let obstacles = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: None,
    };
    let planner = Planner::new(&rm, &cfg.arm, &cfg.plan, obstacles, model(&cfg)).unwrap();
    assert!(!planner.blocked_nodes().is_empty());
    assert!(
        planner
            .blocked_nodes()
            .iter()
            .all(|&(_, b)| b == Blocker::KeepOut { index: 0 })
    );
    assert_eq!(
        planner.move_blocker(&start, &goal),
        Some(Blocker::KeepOut { index: 0 })
    );
    let b = &cfg.plan.keep_out[0];
    for graph in GRAPHS {
        let plan = planner.plan(&start, &goal, graph).unwrap();
        assert_sound(&cfg, &rm, &planner, &start, &goal, &plan);
        assert!(plan.path.len() >= 3, "{graph:?}: no detour");
        assert!(plan.length_deg > 80.0 + 1.0);
        for seg in plan.path.windows(2) {
            assert!(!b.meets_segment(&seg[0], &seg[1]));
        }
        assert!(plan.waypoints.iter().all(|w| !b.contains(&w.joints_deg)));
        assert!(plan.waypoints.iter().any(|w| w.joints_deg[2] > 20.0));
    }
}

#[test]
fn refusals_name_their_reason() {
    let mut cfg = config(500);
    let rm = roadmap(&cfg, &random_configs(&cfg, 500, 4));
    wall(&mut cfg, 20.0);
    let obstacles = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: None,
    };
    let planner = Planner::new(&rm, &cfg.arm, &cfg.plan, obstacles, model(&cfg)).unwrap();
    let free = [-40.0, 0.0, -30.0];
    let err = planner
        .plan(&free, &[0.0, 10.0, -30.0], GraphKind::Knn)
        .unwrap_err();
    assert_eq!(
        err,
        PlanError::Blocked {
            which: Endpoint::Goal,
            reason: Blocker::KeepOut { index: 0 }
        }
    );
    assert!(
        err.to_string().contains("goal is in a blocked region"),
        "{err}"
    );
    assert!(err.to_string().contains("plan.keep_out[0]"), "{err}");
    let err = planner
        .plan(&[5.0, 0.0, 0.0], &free, GraphKind::Report)
        .unwrap_err();
    assert!(
        matches!(
            err,
            PlanError::Blocked {
                which: Endpoint::Start,
                ..
            }
        ),
        "{err}"
    );

    let err = planner
        .plan(&free, &[0.0, 95.0, 30.0], GraphKind::Knn)
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(
        err,
        PlanError::OutsideLimits {
            which: Endpoint::Goal,
            ..
        }
    ));
    assert!(
        msg.contains("shoulder") && msg.contains("95") && msg.contains("90"),
        "{msg}"
    );
    let err = planner
        .plan(&[-180.0, 0.0, 0.0], &free, GraphKind::Knn)
        .unwrap_err();
    assert!(err.to_string().starts_with("start waist = -180°"), "{err}");
    let err = planner
        .plan(&free, &[f64::NAN, 0.0, 0.0], GraphKind::Knn)
        .unwrap_err();
    assert!(matches!(err, PlanError::OutsideLimits { .. }), "{err}");
    let err = planner
        .plan(&free, &[1.0, 2.0], GraphKind::Knn)
        .unwrap_err();
    assert!(matches!(
        err,
        PlanError::Dimension {
            expected: 3,
            got: 2,
            ..
        }
    ));
    // Reaching down through the floor.
    let err = planner
        .plan(&[0.0, 90.0, 100.0], &free, GraphKind::Knn)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "start is in a blocked region: the arm would touch the floor"
    );

    // A wall through the whole range: nothing gets across.
    wall(&mut cfg, 110.0);
    let obstacles = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: None,
    };
    let planner = Planner::new(&rm, &cfg.arm, &cfg.plan, obstacles, model(&cfg)).unwrap();
    let err = planner
        .plan(&free, &[40.0, 0.0, -30.0], GraphKind::Knn)
        .unwrap_err();
    assert!(matches!(err, PlanError::Unreachable { .. }), "{err}");
    assert!(err.to_string().contains("unreachable"), "{err}");
    // The complete report graph cannot be exhausted; its search gives up.
    let err = planner
        .plan(&free, &[40.0, 0.0, -30.0], GraphKind::Report)
        .unwrap_err();
    assert!(matches!(err, PlanError::RepairLimit(_)), "{err}");
    assert!(err.to_string().contains("no collision-free path"), "{err}");
}

#[test]
fn a_query_between_knn_components_is_an_error_that_says_so() {
    let mut cfg = config(400);
    // The gap between the bands is unseen; the report graph may jump it
    // only with the seen region off (`seen_region.rs` tests it on).
    cfg.plan.seen_radius_deg = 1e4;
    // Two bands of waist angles with nothing in between.
    let nodes: Vec<Vec<f64>> = random_configs(&cfg, 3000, 5)
        .into_iter()
        .filter(|q| q[0].abs() > 45.0)
        .take(400)
        .collect();
    let rm = roadmap(&cfg, &nodes);
    assert!(rm.valid_components() >= 2);
    let planner =
        Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    let (a, b) = ([-55.0, 0.0, -20.0], [55.0, 0.0, -20.0]);
    let err = planner.plan(&a, &b, GraphKind::Knn).unwrap_err();
    assert!(matches!(err, PlanError::Components { .. }), "{err}");
    assert!(err.to_string().contains("different components"), "{err}");
    // The report graph is complete: it jumps the gap.
    let plan = planner.plan(&a, &b, GraphKind::Report).unwrap();
    assert_sound(&cfg, &rm, &planner, &a, &b, &plan);
}
