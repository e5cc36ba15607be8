//! The daemon in sim mode against the races and faults that used to leave
//! it alive but useless: a halt right after a goal's reply, a halt while a
//! `POINT`/`MOVE` reply is still on the line, a burst of preempting goals,
//! a controller reply late past its timeout, a controller gone silent.
//! Every halt decision must put `HALT` on the wire within 50 ms (timed on
//! the simulated controller, from the decision to the arrival of the
//! `HALT` line), the link must stay up and the next goal be reached.
//!
//! `VISROAD_RACE_RUNS` sets how often each race repeats (default 3; the
//! 50-run figures in docs/results/control.md use 50); with
//! `VISROAD_RESULTS_DIR` each race and the soak write their figures there
//! as JSON.

use std::time::{Duration, Instant};

use crate::common::sim_daemon::{
    SimDaemon, config, config_file, events, follow, is_last, model, one_at_a_time,
    unseen_configuration, wait_streaming, wait_until_moving,
};
use visroad::daemon::client::{GoalStream, IpcClient, joint_goal};
use visroad::daemon::halt_gate::HaltRecord;
use visroad_crs::sim::{Fault, Received};
use visroad_ipc::{AbortReason, GoalEvent, GoalResponse, RejectReason, WireCode};

const HALT_WITHIN: Duration = Duration::from_millis(50);

fn runs() -> usize {
    std::env::var("VISROAD_RACE_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3)
}

/// The first `HALT` that arrived at the controller after `decided`.
fn halt_arrival(log: &[Received], decided: Instant) -> Option<Instant> {
    log.iter()
        .filter(|r| r.line.trim().eq_ignore_ascii_case("HALT") && r.arrived >= decided)
        .map(|r| r.arrived)
        .min()
}

/// Asserts every halt decided since record `from` reached the wire in time;
/// returns the delays.
fn halts_on_the_wire(d: &SimDaemon, from: usize) -> Vec<Duration> {
    let log = d.sim().received();
    let records: Vec<HaltRecord> = d.daemon.halts().into_iter().skip(from).collect();
    assert!(!records.is_empty(), "no halt was decided");
    records
        .iter()
        .map(|r| {
            let at = halt_arrival(&log, r.decided)
                .unwrap_or_else(|| panic!("no HALT reached the controller for {r:?}"));
            let after = at - r.decided;
            assert!(
                after < HALT_WITHIN,
                "HALT on the wire {after:?} after {r:?}"
            );
            after
        })
        .collect()
}

fn last_event(rs: &[GoalResponse]) -> (GoalEvent, u32) {
    let r = rs.last().unwrap();
    (GoalEvent::try_from(r.event).unwrap(), r.reason)
}

/// The link is up and the arm goes where it is told.
fn next_goal_is_reached(d: &SimDaemon, id: u64) {
    let goal = d.unseen(id);
    let rs = follow(&d.goal(id, &goal));
    let (event, reason) = last_event(&rs);
    assert_eq!(
        event,
        GoalEvent::Done,
        "{:?}, ending with reason {}",
        events(&rs),
        if event == GoalEvent::Rejected {
            RejectReason::describe(reason)
        } else {
            AbortReason::describe(reason)
        }
    );
}

/// Prints the delays; with `VISROAD_RESULTS_DIR`, writes them as `{file}.json` there.
fn report(name: &str, file: &str, delays: &[Duration]) {
    let max = delays.iter().max().copied().unwrap_or_default();
    let mean = delays.iter().sum::<Duration>() / delays.len().max(1) as u32;
    eprintln!(
        "{name}: {} halts, decision to HALT on the wire mean {mean:?} max {max:?}",
        delays.len()
    );
    if let Ok(dir) = std::env::var("VISROAD_RESULTS_DIR") {
        let v = serde_json::json!({
            "test": name,
            "runs": runs(),
            "halts": delays.len(),
            "limit_ms": HALT_WITHIN.as_secs_f64() * 1e3,
            "mean_ms": mean.as_secs_f64() * 1e3,
            "max_ms": max.as_secs_f64() * 1e3,
            "delays_ms": delays.iter().map(|d| d.as_secs_f64() * 1e3).collect::<Vec<_>>(),
        });
        let path = std::path::Path::new(&dir).join(format!("{file}.json"));
        std::fs::write(path, format!("{v:#}\n")).unwrap();
    }
}

/// Waits for the first response of `s` (Accepted, or a rejection).
fn first(s: &GoalStream) -> GoalResponse {
    s.next(Duration::from_secs(30))
        .unwrap()
        .expect("an answer within 30 s")
}

#[test]
fn a_halt_right_after_a_goal_reply_is_on_the_wire_within_50_ms() {
    let d = SimDaemon::start("halt_reply", &[]);
    let mut delays = Vec::new();
    for run in 0..runs() as u64 {
        let from = d.daemon.halts().len();
        let s = d.goal(100 + run, &d.far_goal());
        assert_eq!(
            GoalEvent::try_from(first(&s).event),
            Ok(GoalEvent::Accepted)
        );
        let answer = d
            .client
            .halt(run, Duration::from_secs(10))
            .unwrap()
            .expect("the halt is answered");
        assert_eq!(answer.halted, 1, "run {run}: the controller confirmed it");
        let (event, reason) = last_event(&follow(&s));
        assert_eq!(event, GoalEvent::Aborted, "run {run}");
        assert_eq!(AbortReason::try_from(reason), Ok(AbortReason::Halted));
        delays.extend(halts_on_the_wire(&d, from));
    }
    report("halt after reply", "halt_after_reply", &delays);
    next_goal_is_reached(&d, 900);
}

#[test]
fn a_halt_while_a_point_or_move_reply_is_on_the_line_is_on_the_wire_within_50_ms() {
    let d = SimDaemon::start("halt_echo", &[]);
    let sim = d.sim();
    let mut delays = Vec::new();
    for run in 0..runs() as u64 {
        let word = if run % 2 == 0 { "POINT" } else { "MOVE" };
        let count = || {
            sim.received()
                .iter()
                .filter(|r| r.line.starts_with(word))
                .count()
        };
        let before = count();
        // Every reply is held back 150 ms, so the halt lands while the
        // reply to the POINT or MOVE just sent is still owed.
        sim.inject(Fault::SlowPrompt(Duration::from_millis(150)));
        let from = d.daemon.halts().len();
        let s = d.goal(200 + run, &d.far_goal());
        let deadline = Instant::now() + Duration::from_secs(20);
        while count() == before {
            assert!(Instant::now() < deadline, "no {word} was sent");
            std::thread::sleep(Duration::from_micros(500));
        }
        let answer = d.client.halt(run, Duration::from_secs(10)).unwrap();
        assert_eq!(answer.map(|a| a.halted), Some(1), "run {run} ({word})");
        sim.inject(Fault::Clear);
        let (event, _) = last_event(&follow(&s));
        assert_eq!(event, GoalEvent::Aborted, "run {run} ({word})");
        delays.extend(halts_on_the_wire(&d, from));
    }
    report("halt mid-reply", "halt_mid_reply", &delays);
    next_goal_is_reached(&d, 901);
}

#[test]
fn a_burst_of_preempting_goals_halts_each_plan_within_50_ms_and_the_last_is_reached() {
    let d = SimDaemon::start("halt_burst", &[]);
    let mut delays = Vec::new();
    for run in 0..runs() as u64 {
        let from = d.daemon.halts().len();
        let s0 = d.goal(1000 * run, &d.far_goal());
        assert_eq!(
            GoalEvent::try_from(first(&s0).event),
            Ok(GoalEvent::Accepted)
        );
        wait_until_moving(&d.sim());
        // The goals first, so that nothing but the 30 ms lies between them.
        let goals: Vec<(u64, Vec<f64>)> = (1..=4)
            .map(|k| (1000 * run + k, d.unseen(1000 * run + k)))
            .collect();
        let streams: Vec<GoalStream> = goals
            .iter()
            .map(|(id, q)| {
                std::thread::sleep(Duration::from_millis(30));
                d.goal(*id, q)
            })
            .collect();
        let (e0, r0) = last_event(&follow(&s0));
        assert_eq!(
            (e0, AbortReason::try_from(r0)),
            (GoalEvent::Aborted, Ok(AbortReason::Preempted))
        );
        let ends: Vec<(GoalEvent, u32)> = streams.iter().map(|s| last_event(&follow(s))).collect();
        let (last, older) = ends.split_last().unwrap();
        assert_eq!(last.0, GoalEvent::Done, "run {run}: {ends:?}");
        for &(e, r) in older {
            let replaced = (e == GoalEvent::Aborted && r == AbortReason::Preempted as u32)
                || (e == GoalEvent::Rejected && r == RejectReason::Busy as u32);
            assert!(replaced, "run {run}: {ends:?}");
        }
        delays.extend(halts_on_the_wire(&d, from));
    }
    report("preemption burst", "preemption_burst", &delays);
}

#[test]
fn a_reply_late_past_its_timeout_aborts_the_goal_and_the_link_recovers_by_itself() {
    let d = SimDaemon::start("late_reply", &[]);
    let sim = d.sim();
    let s = d.goal(1, &d.far_goal());
    assert_eq!(
        GoalEvent::try_from(first(&s).event),
        Ok(GoalEvent::Accepted)
    );
    wait_until_moving(&sim);
    // The next reply comes 6 s late: past every query and configuration timeout.
    sim.inject(Fault::LatePromptOnce(Duration::from_secs(6)));
    let (event, reason) = last_event(&follow(&s));
    assert_eq!(
        (event, AbortReason::try_from(reason)),
        (GoalEvent::Aborted, Ok(AbortReason::DriverFault))
    );
    let halted = sim
        .received()
        .iter()
        .any(|r| r.line.trim().eq_ignore_ascii_case("HALT"));
    assert!(halted, "the arm was halted");
    next_goal_is_reached(&d, 2);
}

#[test]
fn a_silent_controller_is_refused_as_a_driver_fault_and_the_daemon_gives_up_in_time() {
    let d = SimDaemon::start("silent", &[("fault_exit_s = 30.0", "fault_exit_s = 3.0")]);
    d.sim().inject(Fault::Silence);
    let silenced = Instant::now();
    // Past daemon.position_fresh_s: no reading the goals could start from.
    std::thread::sleep(Duration::from_secs(1));
    let mut reasons = Vec::new();
    let mut id = 10;
    while !d.daemon.ended() {
        assert!(
            silenced.elapsed() < Duration::from_secs(40),
            "the daemon did not give up"
        );
        let s = d.goal(id, &d.unseen(id));
        // The answer, unless the daemon gave up before the goal reached it.
        let mut last = None;
        while last.is_none() && !d.daemon.ended() {
            last = s.next(Duration::from_millis(200)).unwrap().filter(is_last);
        }
        if let Some(r) = last {
            assert_eq!(
                GoalEvent::try_from(r.event),
                Ok(GoalEvent::Rejected),
                "{r:?}"
            );
            reasons.push(RejectReason::try_from(r.reason).unwrap());
        }
        id += 1;
        std::thread::sleep(Duration::from_millis(300));
    }
    let gave_up = silenced.elapsed();
    assert!(!reasons.is_empty());
    assert!(
        reasons
            .iter()
            .all(|r| matches!(r, RejectReason::DriverFault | RejectReason::Unavailable)),
        "{reasons:?}"
    );
    let SimDaemon { daemon, .. } = d;
    let why = daemon.wait().expect_err("giving up is an error exit");
    assert!(why.to_string().contains("link"), "{why}");
    eprintln!("silent controller: gave up after {gave_up:?} ({why}); refusals {reasons:?}");
}

/// The same fault through the binary: `visroad daemon --sim` as a child
/// whose in-process controller falls silent 2 s after connecting
/// (`crs.sim.silent_after_s`). Goals
/// meanwhile are refused with a reason that says so, and the process exits
/// non-zero (so systemd restarts it) once `daemon.fault_exit_s` has passed.
#[test]
fn the_daemon_process_exits_non_zero_when_the_controller_stays_silent() {
    let _one = one_at_a_time();
    let (cfg, text) = config(
        "silent_bin",
        &[
            ("silent_after_s = 0.0", "silent_after_s = 2.0"),
            ("fault_exit_s = 30.0", "fault_exit_s = 10.0"),
        ],
    );
    let (_tmp, cfg_path) = config_file(&text);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args([
            "-q",
            "--config",
            cfg_path.to_str().unwrap(),
            "daemon",
            "--sim",
        ])
        .args(["--model", model().1.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_streaming(&cfg);
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let started = Instant::now();
    // Past the silence's start and daemon.position_fresh_s.
    std::thread::sleep(Duration::from_secs(3));
    let mut reasons = Vec::new();
    let mut id = 10;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("the daemon did not give up within 60 s; refusals {reasons:?}");
        }
        id += 1;
        let goal = unseen_configuration(&cfg, id);
        if let Ok(Some(s)) = client.send_goal(joint_goal(id, &goal), &[]) {
            // The answer, unless the process ends before the goal reaches it.
            let mut last = None;
            while last.is_none() && child.try_wait().unwrap().is_none() {
                last = s
                    .next(Duration::from_millis(200))
                    .ok()
                    .flatten()
                    .filter(is_last);
            }
            if let Some(r) = last {
                assert_eq!(
                    GoalEvent::try_from(r.event),
                    Ok(GoalEvent::Rejected),
                    "{r:?}"
                );
                reasons.push(RejectReason::try_from(r.reason).unwrap());
            }
        }
        std::thread::sleep(Duration::from_millis(300));
    };
    assert_eq!(status.code(), Some(1), "exit status {status:?}");
    assert!(!reasons.is_empty(), "no goal was refused before the exit");
    assert!(
        reasons
            .iter()
            .all(|r| matches!(r, RejectReason::DriverFault | RejectReason::Unavailable)),
        "{reasons:?}"
    );
    eprintln!(
        "silent controller (binary): exit {status:?} {:?} after streaming; refusals {reasons:?}",
        started.elapsed()
    );
}

/// The process's resident set, kB.
fn rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status")
}

/// `VISROAD_SOAK_GOALS` joint goals (default 1000) at random targets
/// inside the limits, each sent 0–300 ms after the previous was accepted
/// (so most preempt a moving arm, some run to the end).
#[test]
#[ignore = "a soak of several minutes: cargo test --test daemon_halts -- --ignored soak"]
fn soak_every_goal_is_answered_and_memory_stays_flat() {
    use rand::{Rng, SeedableRng};
    let n: usize = std::env::var("VISROAD_SOAK_GOALS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let d = SimDaemon::start("soak", &[]);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(19);
    let limits: Vec<[f64; 2]> = d.cfg.arm.learned_joints().map(|j| j.limits_deg).collect();
    let started = Instant::now();
    let (mut rss_100, mut stale) = (0, Vec::new());
    let mut ends = std::collections::BTreeMap::<String, usize>::new();
    let mut prev: Option<GoalStream> = None;
    for k in 0..n {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| {
                let margin = 0.1 * (l[1] - l[0]);
                rng.random_range(l[0] + margin..l[1] - margin)
            })
            .collect();
        let s = d.goal(k as u64 + 1, &q);
        let r = first(&s);
        if let Some(p) = prev.take() {
            let rs = follow(&p);
            *ends.entry(format!("{:?}", last_event(&rs).0)).or_default() += 1;
        }
        if is_last(&r) {
            *ends.entry(format!("{:?}", last_event(&[r]).0)).or_default() += 1;
        } else {
            prev = Some(s);
        }
        if let Some(t) = d.daemon.stale_thread() {
            stale.push((k, t));
        }
        if k + 1 == 100 {
            rss_100 = rss_kb();
        }
        std::thread::sleep(Duration::from_millis(rng.random_range(0..300)));
    }
    if let Some(p) = prev.take() {
        *ends
            .entry(format!("{:?}", last_event(&follow(&p)).0))
            .or_default() += 1;
    }
    let rss_end = rss_kb();
    let answered: usize = ends.values().sum();
    let growth = (rss_end as f64 - rss_100 as f64) / rss_100 as f64 * 100.0;
    let summary = serde_json::json!({
        "goals": n,
        "answered": answered,
        "ends": ends,
        "rss_kb_at_goal_100": rss_100,
        "rss_kb_at_end": rss_end,
        "rss_growth_percent": growth,
        "stale_heartbeats": stale.len(),
        "elapsed_s": started.elapsed().as_secs_f64(),
    });
    println!("{summary}");
    if let Ok(dir) = std::env::var("VISROAD_RESULTS_DIR") {
        let path = std::path::Path::new(&dir).join("soak.json");
        std::fs::write(path, format!("{summary:#}\n")).unwrap();
    }
    assert_eq!(answered, n, "every goal answered exactly once: {ends:?}");
    assert!(stale.is_empty(), "heartbeats went stale: {stale:?}");
    assert!(growth < 5.0, "RSS grew {growth:.1} % from goal 100 to {n}");
}
