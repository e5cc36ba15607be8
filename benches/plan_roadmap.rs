//! Roadmap planning at the report's size: 3645 training configurations of
//! a simulated sequence dataset (the report's 4320 frames, 3645 of them for
//! training). Graph build, and random queries (shortcutting and waypoint
//! timing included) without obstacles, and with a box in the workspace,
//! rendered by the simulator, as the visual obstacle.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::{Config, GraphKind};
use visroad::dataset::synth::{Mode, SynthSpec, plan_angles, sample_free};
use visroad::plan::simulated::{WORKSPACE_BOX, node_silhouettes, obstacle_silhouettes};
use visroad::plan::{
    ExecutionModel, Obstacles, Planner, Polling, ReportPoints, Roadmap, VisualInput, VisualObstacle,
};

fn report_nodes(cfg: &Config) -> Vec<Vec<f64>> {
    let spec = SynthSpec {
        n: 4320,
        mode: Mode::Sequence,
        seed: cfg.seeds.dataset,
        configurations: None,
        frames: visroad::imageio::FileFormat::Png,
    };
    let mut angles = plan_angles(cfg, &spec).0;
    angles.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(1));
    angles.truncate(3645);
    angles
}

/// Waypoint timing at the driver's SPEED; its cost does not depend on the polling figures.
fn model(cfg: &Config) -> ExecutionModel {
    let polling = Polling {
        command_s: 0.04,
        poll_s: 0.156,
        read_s: 0.104,
        confirm_polls: 1,
    };
    ExecutionModel::new(&cfg.arm, cfg.crs.speed_percent as f64, polling)
}

fn plan(c: &mut Criterion) {
    let cfg = Config::embedded().unwrap();
    let nodes = report_nodes(&cfg);
    let (rm, stats) = Roadmap::build(
        &cfg.arm,
        &cfg.plan,
        cfg.seeds.kmeans,
        &nodes,
        ReportPoints::Joints,
    )
    .unwrap();
    eprintln!("{stats:?}");
    c.bench_function("plan_build_3645", |b| {
        b.iter(|| {
            Roadmap::build(
                &cfg.arm,
                &cfg.plan,
                cfg.seeds.kmeans,
                &nodes,
                ReportPoints::Joints,
            )
            .unwrap()
        })
    });

    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let ends: Vec<Vec<f64>> = (0..2000).map(|_| sample_free(&cfg, &mut rng)).collect();
    let open = Planner::new(&rm, &cfg.arm, &cfg.plan, Obstacles::default(), model(&cfg)).unwrap();
    for graph in [GraphKind::Knn, GraphKind::Report] {
        let mut k = 0;
        c.bench_function(&format!("plan_query_{}_3645", graph.name()), |b| {
            b.iter(|| {
                k = (k + 2) % ends.len();
                open.plan(&ends[k], &ends[k + 1], graph)
            })
        });
    }

    let silhouettes = node_silhouettes(&cfg, &nodes, cfg.learn.silhouette_min_fill);
    let obstacle = VisualObstacle::new(
        obstacle_silhouettes(&cfg, &[WORKSPACE_BOX]),
        cfg.plan.obstacle_margin_cells,
    );
    let visual = Obstacles {
        keep_out: &[],
        visual: Some(VisualInput {
            obstacle: &obstacle,
            silhouettes: &silhouettes,
        }),
    };
    let blocked = Planner::new(&rm, &cfg.arm, &cfg.plan, visual, model(&cfg)).unwrap();
    eprintln!(
        "{} of {} nodes blocked by the box",
        blocked.blocked_nodes().len(),
        rm.len()
    );
    let free: Vec<&Vec<f64>> = ends
        .iter()
        .filter(|q| blocked.point_blocker(q).is_none())
        .collect();
    let mut k = 0;
    // The obstacle is new for every query: blocking the nodes is part of the cost.
    c.bench_function("plan_query_knn_obstacle_3645", |b| {
        b.iter(|| {
            k = (k + 2) % (free.len() - 1);
            let planner = Planner::new(&rm, &cfg.arm, &cfg.plan, visual, model(&cfg)).unwrap();
            planner.plan(free[k], free[k + 1], GraphKind::Knn)
        })
    });
}

criterion_group!(benches, plan);
criterion_main!(benches);
