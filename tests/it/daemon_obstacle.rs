//! Obstacles the daemon sees live (`daemon.live_obstacles`), in sim mode: a
//! box in the scene between two configurations, found nowhere but in the
//! cameras' views, makes the daemon route around it; a box dropped onto
//! the path mid-move (`sim.obstacles[].appear_s`) halts the arm before it
//! gets there. The box is placed from the direct plan (no box) between the
//! two configurations, so the test does not depend on hand-picked numbers;
//! the ground truth is the arm's capsules against the box.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::common::sim_daemon::{
    SimDaemon, config, events, follow, learned, model, training_angles,
};

use visroad::config::{BoxObstacle, Config};
use visroad::daemon::goal_input::plan_goal;
use visroad::daemon::run::load_model;
use visroad::kinematics::collision::touches_box;
use visroad::kinematics::forward;
use visroad::plan::simulated::obstacle_silhouettes;
use visroad::plan::validity::lerp_into;
use visroad::plan::{Plan, VisualObstacle};
use visroad::rig::crs::execution_model;
use visroad_crs::sim::SimHandle;
use visroad_ipc::{AbortReason, GoalEvent, WireCode};

/// Side of the box, metres.
const SIDE_M: f64 = 0.12;

/// Two configurations, the direct plan between them and a box on it.
struct Scenario {
    from: Vec<f64>,
    to: Vec<f64>,
    direct: Plan,
    bx: BoxObstacle,
}

/// Joint-space points every degree or so along `path`.
fn dense(path: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out = vec![path[0].clone()];
    for ab in path.windows(2) {
        let len = ab[0]
            .iter()
            .zip(&ab[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let n = len.ceil().max(1.0) as usize;
        let mut q = vec![0.0; ab[0].len()];
        for i in 1..=n {
            lerp_into(&ab[0], &ab[1], i as f64 / n as f64, &mut q);
            out.push(q.clone());
        }
    }
    out
}

/// The largest joint distance of any of `qs` from the nearest point of `path`.
fn deviation(qs: &[Vec<f64>], path: &[Vec<f64>]) -> f64 {
    let line = dense(path);
    qs.iter()
        .map(|q| {
            line.iter()
                .map(|p| {
                    p.iter()
                        .zip(q)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// From the shared model's first pose (where the tests start the arm) to a
/// far training configuration whose direct plan passes, at `at` of its
/// length, a place where a box: touches the arm there, not before
/// `clear.0` of the way nor after `clear.1`;
/// is seen in both views; and leaves a way around it through the roadmap.
fn scenario(cfg: &Config, at: f64, clear: (f64, f64)) -> Scenario {
    let planning = load_model(&model().1).unwrap();
    let exec = execution_model(cfg).unwrap();
    let from = training_angles()[0].clone();
    let mut far: Vec<&Vec<f64>> = training_angles().iter().collect();
    let d = |q: &[f64]| q.iter().zip(&from).map(|(a, b)| (a - b).abs()).sum::<f64>();
    far.sort_by(|a, b| d(b).total_cmp(&d(a)));
    let touches =
        |bx: &BoxObstacle, q: &[f64]| touches_box(&cfg.arm, &cfg.arm.full_joints(q), &bx.aabb());
    for to in far.into_iter().step_by(7).take(40) {
        let Ok(direct) = plan_goal(cfg, &planning, &exec, &from, to, None) else {
            continue;
        };
        let line = dense(&direct.path);
        let mid = &line[((line.len() - 1) as f64 * at).round() as usize];
        let tool = forward(&cfg.arm, &cfg.arm.full_joints(mid)).capsules(&cfg.arm.radii_m)[3].b;
        let c = [tool.x, tool.y, tool.z];
        let bx = BoxObstacle {
            min_m: c.map(|v| v - SIDE_M / 2.0),
            max_m: c.map(|v| v + SIDE_M / 2.0),
            albedo: 200.0,
            appear_s: None,
        };
        let n = line.len() as f64;
        let (a, b) = ((n * clear.0) as usize, (n * clear.1) as usize);
        let ends = line[..a].iter().chain(&line[b..]);
        if bx.min_m[2] < 0.05 || ends.clone().any(|q| touches(&bx, q)) {
            continue;
        }
        let seen = obstacle_silhouettes(cfg, &[bx]);
        if seen.iter().any(|m| m.count() < 40 || m.count() > 1500) {
            continue;
        }
        let obstacle = VisualObstacle::new(seen, cfg.plan.obstacle_margin_cells);
        let Ok(around) = plan_goal(cfg, &planning, &exec, &from, to, Some(&obstacle)) else {
            continue;
        };
        let clear = dense(&around.path).iter().all(|q| !touches(&bx, q));
        if clear && deviation(&around.path, &direct.path) > 5.0 {
            return Scenario {
                from,
                to: to.clone(),
                direct,
                bx,
            };
        }
    }
    panic!(
        "no configuration pair of the shared model has a box on its direct path with a way around it"
    );
}

/// The `[[sim.obstacles]]` table of `bx`, to append to the configuration.
fn box_toml(bx: &BoxObstacle) -> String {
    let appear = bx
        .appear_s
        .map(|t| format!("appear_s = {t:?}\n"))
        .unwrap_or_default();
    format!(
        "[[sim.obstacles]]\nmin_m = {:?}\nmax_m = {:?}\nalbedo = {:?}\n{appear}\n",
        bx.min_m, bx.max_m, bx.albedo
    )
}

/// Samples the simulated arm's joints every 5 ms until stopped.
struct Sampler {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Vec<(Instant, Vec<f64>)>>,
}

impl Sampler {
    fn start(sim: SimHandle) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let handle = std::thread::spawn(move || {
            let mut out = Vec::new();
            while !s.load(Ordering::Relaxed) {
                out.push((Instant::now(), sim.joints_deg()));
                std::thread::sleep(Duration::from_millis(5));
            }
            out
        });
        Self { stop, handle }
    }

    fn finish(self) -> Vec<(Instant, Vec<f64>)> {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap()
    }
}

/// A daemon with `bx` in the scene, and the instant before it started; its
/// arm starts at the scenario's start (the harness starts every arm at the
/// shared model's first pose).
fn daemon(tag: &str, bx: &BoxObstacle) -> (SimDaemon, Instant) {
    let with_box = format!("\n{}[dataset]", box_toml(bx));
    SimDaemon::start_timed(tag, &[("\n[dataset]", with_box.as_str())])
}

#[test]
fn a_box_between_two_configurations_is_routed_around() {
    let (cfg, _) = config("obstacle_route", &[]);
    let s = scenario(&cfg, 0.5, (0.2, 0.8));
    let (d, _) = daemon("obstacle_route", &s.bx);
    // The box needs `obstacle_persist_s` of frames before it counts.
    std::thread::sleep(Duration::from_secs_f64(cfg.daemon.obstacle_persist_s + 0.5));
    let here = deviation(&[d.at()], std::slice::from_ref(&s.from));
    assert!(
        here < 1.0,
        "the arm starts {here:.1}° from the scenario's start"
    );
    let sampler = Sampler::start(d.sim());
    let rs = follow(&d.goal(1, &s.to));
    let went = sampler.finish();
    let ev = events(&rs);
    let why = AbortReason::describe(rs.last().unwrap().reason);
    assert_eq!(ev.first(), Some(&GoalEvent::Accepted), "{ev:?}");
    assert_eq!(ev.last(), Some(&GoalEvent::Done), "{ev:?} ({why})");
    let at = d.at();
    for (j, (a, g)) in at.iter().zip(&s.to).enumerate() {
        assert!(
            (a - g).abs() <= 2.0,
            "joint {j}: at {a:.2}°, the goal was {g:.2}°"
        );
    }
    let went: Vec<Vec<f64>> = went.iter().map(|(_, q)| learned(&d.cfg, q)).collect();
    let off = deviation(&went, &s.direct.path);
    assert!(
        off > 5.0,
        "the arm followed the direct plan (at most {off:.1}° off it) through the box"
    );
    let hit = went
        .iter()
        .find(|q| touches_box(&d.cfg.arm, &d.cfg.arm.full_joints(q), &s.bx.aabb()));
    assert!(hit.is_none(), "the arm touched the box at {hit:?}");
    let planning = load_model(&model().1).unwrap();
    let exact = VisualObstacle::new(obstacle_silhouettes(&d.cfg, &[s.bx]), 0);
    let sil = &planning.model.silhouettes;
    for q in &went {
        let k = planning.roadmap.nearest_node(q) as usize;
        assert!(
            !exact.blocks([sil.image(k, 0), sil.image(k, 1)]),
            "the arm passed {q:?}, whose nearest node {k} the box blocks"
        );
    }
}

#[test]
fn a_box_dropped_onto_the_path_halts_the_arm_before_contact() {
    let (cfg, _) = config("obstacle_drop", &[]);
    let s = scenario(&cfg, 0.75, (0.6, 0.9));
    // The box appears this long after the cameras start (frame clock),
    // which is somewhere between the daemon's start and its streaming: the
    // move, sent once it streams, is then at most 45 % of its time on.
    let appear_s = 0.45 * s.direct.duration_s + 0.3;
    let bx = BoxObstacle {
        appear_s: Some(appear_s),
        ..s.bx
    };
    let (d, t0) = daemon("obstacle_drop", &bx);
    // Sent now, the goal starts before the box appears (the cameras started
    // after `t0`) and is at most (appear_s - 0.3 s) / duration of the way
    // on when it does (they started before now): before the box at 3/4.
    let ready = t0.elapsed().as_secs_f64();
    assert!(
        ready < appear_s - 0.5,
        "the daemon took {ready:.1} s to stream: the box may appear before the goal"
    );
    let sampler = Sampler::start(d.sim());
    let rs = follow(&d.goal(1, &s.to));
    let went = sampler.finish();
    let ev = events(&rs);
    let last = rs.last().unwrap();
    let halts = d.daemon.halts();
    let blocked = halts
        .iter()
        .find(|h| h.reason == "Blocked")
        .unwrap_or_else(|| panic!("no Blocked halt: {halts:?}; goal {ev:?}"));
    assert!(
        blocked.sent.is_some(),
        "the HALT never went out: {blocked:?}"
    );
    assert!(
        d.sim()
            .received()
            .iter()
            .any(|r| r.line.trim().eq_ignore_ascii_case("HALT") && r.arrived >= blocked.decided),
        "no HALT reached the controller"
    );
    let moved = went
        .first()
        .zip(went.last())
        .is_some_and(|(a, b)| a.1 != b.1);
    assert!(moved, "the arm never moved");
    let hit = went
        .iter()
        .find(|(_, q)| touches_box(&d.cfg.arm, q, &bx.aabb()));
    if let Some((at, q)) = hit {
        let after = at.saturating_duration_since(blocked.decided).as_secs_f64()
            - blocked.decided.saturating_duration_since(*at).as_secs_f64();
        panic!(
            "the arm touched the box at {q:?}, {after:+.2} s after the halt was decided; goal {ev:?}"
        );
    }
    let accepted = ev.iter().filter(|e| **e == GoalEvent::Accepted).count();
    match (GoalEvent::try_from(last.event).unwrap(), accepted) {
        // Planned again from a fresh reading, around the box, and reached.
        (GoalEvent::Done, 2) => {}
        // No way around it from where the arm stopped.
        (GoalEvent::Aborted, _) if last.reason == AbortReason::Blocked as u32 => {
            let words = last.detail.get().unwrap_or_default().to_string();
            assert!(words.contains("obstacle"), "{words}");
        }
        // Planned again, then halted by supervision: on this shared machine
        // the estimates may stall past `estimate_stale_s` (CameraLost); the
        // second motion was still watched for contact above.
        (GoalEvent::Aborted, 2) if last.reason != AbortReason::Blocked as u32 => {
            eprintln!(
                "planned again around the box, then aborted {}",
                AbortReason::describe(last.reason)
            );
        }
        other => panic!("the goal ended {other:?}: {ev:?}"),
    }
}
