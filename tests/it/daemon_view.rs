//! The daemon's view health end to end in sim mode: a light step during
//! motion is no reason to stop; a camera knocked sideways mid-goal halts
//! the arm and refuses goals, with the reason in the status and in the
//! goal replies, until its view is back; a covered camera likewise.
//! Disturbances come from `sim.disturb`, in seconds since the cameras started.

use std::time::{Duration, Instant};

use visroad_ipc::{AbortReason, GoalEvent, GoalResponse, RejectReason, StatusMsg, WireCode};

use visroad::dataset::Dataset;

use crate::common::sim_daemon::{
    SimDaemon, config, config_file, events, follow, learned, model, one_at_a_time,
};
use crate::common::{ok, visroad};

/// How a goal's stream ended: its last event, its reason code and words.
fn outcome(rs: &[GoalResponse]) -> (GoalEvent, u32, String) {
    let r = rs.last().unwrap();
    let words = r.detail.get().unwrap_or_default().to_string();
    (GoalEvent::try_from(r.event).unwrap(), r.reason, words)
}

fn disturbed(s: &StatusMsg, cam: usize) -> bool {
    s.view_disturbed(cam).is_some()
}

fn halts_received(d: &SimDaemon) -> usize {
    d.sim()
        .received()
        .iter()
        .filter(|r| r.line.trim().eq_ignore_ascii_case("HALT"))
        .count()
}

/// A goal to the far side of the training sequence, followed to its end.
fn far_goal(d: &SimDaemon, id: u64) -> (Vec<GoalResponse>, Duration) {
    let started = Instant::now();
    let rs = follow(&d.goal(id, &d.far_goal()));
    (rs, started.elapsed())
}

#[test]
fn a_light_step_during_motion_halts_nothing() {
    // Steps every 2 s of frame clock (up, down, up, ...), each within 0.5 s.
    let d = SimDaemon::start(
        "view_light",
        &[("light_step_period_s = 30.0", "light_step_period_s = 2.0")],
    );
    let began = Instant::now();
    let mut moving = Duration::ZERO;
    let mut id = 0;
    // Goals back to back over four periods: motion spans the steps.
    while began.elapsed() < Duration::from_secs(12) {
        id += 1;
        let (rs, took) = far_goal(&d, id);
        let (ev, reason, words) = outcome(&rs);
        assert_eq!(
            ev,
            GoalEvent::Done,
            "goal {id}: {:?} {} ({words})",
            events(&rs),
            AbortReason::describe(reason)
        );
        moving += took;
    }
    assert!(
        moving.as_secs_f64() >= 0.8 * began.elapsed().as_secs_f64(),
        "the arm moved {moving:?} of {:?}: too little to have met the steps",
        began.elapsed()
    );
    let s = d.wait_status("a status", Duration::from_secs(2), |_| true);
    assert!(!disturbed(&s, 0) && !disturbed(&s, 1), "{:?}", s.views);
    assert_eq!(halts_received(&d), 0, "nothing was halted");
}

#[test]
fn a_camera_shifted_mid_goal_halts_the_arm_and_recovers_once_it_is_back() {
    let d = SimDaemon::start(
        "view_shift",
        &[(
            "scene = \"lab\"",
            "scene = \"lab\"\ndisturb = [{ camera = 0, kind = \"shift\", from_s = 3.0, to_s = 7.0, px = 6 }]",
        )],
    );
    // Goals back to back until the shift stops one.
    let mut id = 0;
    let aborted = loop {
        id += 1;
        assert!(id < 30, "the shift never stopped a goal");
        let (rs, _) = far_goal(&d, id);
        match outcome(&rs) {
            (GoalEvent::Done, ..) => continue,
            (ev, reason, words) => {
                assert_eq!(
                    (ev, reason),
                    (GoalEvent::Aborted, AbortReason::ViewDisturbed as u32),
                    "goal {id}: {:?} ({words})",
                    events(&rs)
                );
                break words;
            }
        }
    };
    assert!(
        aborted.contains("camera 0") && aborted.contains("foreground"),
        "{aborted}"
    );
    assert!(halts_received(&d) >= 1, "HALT reached the controller");
    let s = d.wait_status("camera 0 disturbed", Duration::from_secs(2), |s| {
        disturbed(s, 0)
    });
    let why = s.view_disturbed(0).unwrap();
    assert!(why.contains("foreground"), "{why}");
    assert!(
        !disturbed(&s, 1),
        "camera 1 saw nothing: {:?}",
        s.view_disturbed(1)
    );
    // A goal meanwhile is refused, with the reason in words.
    id += 1;
    let rs = follow(&d.goal(id, &d.far_goal()));
    let (ev, reason, words) = outcome(&rs);
    assert_eq!(
        (ev, reason),
        (GoalEvent::Rejected, RejectReason::ViewDisturbed as u32),
        "{words}"
    );
    assert!(words.contains("camera 0's view is disturbed"), "{words}");
    // Back after to_s, healthy after vision.health.hold_s: goals are taken.
    d.wait_status("camera 0 healthy again", Duration::from_secs(20), |s| {
        !disturbed(s, 0)
    });
    id += 1;
    let (rs, _) = far_goal(&d, id);
    let (ev, reason, words) = outcome(&rs);
    assert_eq!(
        ev,
        GoalEvent::Done,
        "{:?} {} ({words})",
        events(&rs),
        AbortReason::describe(reason)
    );
}

#[test]
fn a_covered_camera_refuses_goals_and_recovers() {
    let d = SimDaemon::start(
        "view_cover",
        &[(
            "scene = \"lab\"",
            "scene = \"lab\"\ndisturb = [{ camera = 1, kind = \"cover\", from_s = 3.0, to_s = 6.0 }]",
        )],
    );
    let s = d.wait_status("camera 1 covered", Duration::from_secs(20), |s| {
        disturbed(s, 1)
    });
    let why = s.view_disturbed(1).unwrap();
    assert!(why.contains("covered"), "{why}");
    assert!(!disturbed(&s, 0), "{:?}", s.view_disturbed(0));
    let rs = follow(&d.goal(1, &d.far_goal()));
    let (ev, reason, words) = outcome(&rs);
    assert_eq!(
        (ev, reason),
        (GoalEvent::Rejected, RejectReason::ViewDisturbed as u32),
        "{words}"
    );
    assert!(words.contains("camera 1's view is disturbed"), "{words}");
    d.wait_status("camera 1 uncovered", Duration::from_secs(20), |s| {
        !disturbed(s, 1)
    });
    let (rs, _) = far_goal(&d, 2);
    assert_eq!(
        events(&rs).last(),
        Some(&GoalEvent::Done),
        "{:?}",
        outcome(&rs)
    );
}

#[test]
fn a_dry_run_refuses_goals_while_the_recorded_view_is_covered() {
    let _one = one_at_a_time();
    let tmp = tempfile::tempdir().unwrap();
    let p = |name: &str| tmp.path().join(name).to_str().unwrap().to_string();
    let (cfg, text) = config(
        "view_dry",
        &[(
            "scene = \"lab\"",
            "scene = \"lab\"\ndisturb = [{ camera = 1, kind = \"cover\", from_s = 1.0, to_s = 2.0 }]",
        )],
    );
    let (_c, cfg_path) = config_file(&text);
    ok(&visroad(&[
        "-q",
        "--config",
        cfg_path.to_str().unwrap(),
        "record",
        "--sim",
        "--duration",
        "3.4",
        "--out",
        &p("rec.mcap"),
    ]));
    // Goal 0 far from the start (still moving when the cover comes), goal
    // 1 under the cover, goal 2 once the view is back.
    let ds = Dataset::open(&model().0.join("ds"), &cfg).unwrap();
    let start = learned(&cfg, &cfg.crs.sim.start_deg);
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&start)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
    };
    let far = (0..ds.len())
        .max_by(|&a, &b| dist(ds.angles(a)).total_cmp(&dist(ds.angles(b))))
        .unwrap();
    let q = |k: usize| {
        ds.angles(k)
            .iter()
            .map(|a| format!("{a:.3}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    std::fs::write(
        tmp.path().join("goals.csv"),
        format!("t_s,goal\n0.5,{}\n1.6,{}\n2.9,{}\n", q(far), q(100), q(200)),
    )
    .unwrap();
    ok(&visroad(&[
        "-q",
        "daemon",
        "--model",
        model().1.to_str().unwrap(),
        "--dry-run",
        "--recording",
        &p("rec.mcap"),
        "--goals",
        &p("goals.csv"),
        "--out",
        &p("log.jsonl"),
    ]));
    let log = std::fs::read_to_string(p("log.jsonl")).unwrap();
    let line = |needle: &str| log.lines().find(|l| l.contains(needle));
    let covered = line("\"view\":1").expect("camera 1's verdict is logged");
    assert!(covered.contains("covered"), "{covered}");
    assert!(
        line("\"view\":0").is_none(),
        "camera 0 stayed healthy: {log}"
    );
    assert!(
        log.contains("{\"disturbed\":null,"),
        "camera 1 recovers: {log}"
    );
    let aborted = line("\"aborted\":\"ViewDisturbed\"").expect("goal 0 halted");
    assert!(aborted.contains("\"goal\":0"), "{aborted}");
    let rejected = line("\"rejected\":\"ViewDisturbed\"").expect("goal 1 refused");
    assert!(
        rejected.contains("\"goal\":1") && rejected.contains("camera 1's view is disturbed"),
        "{rejected}"
    );
    assert!(
        log.lines()
            .any(|l| l.contains("\"goal\":2") && l.contains("\"plan\"")),
        "goal 2 is taken once the view is back: {log}"
    );
}
