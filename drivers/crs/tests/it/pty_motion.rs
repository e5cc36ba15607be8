//! Integration over a pty pair against the simulated controller: connect
//! (plain and through either ACI handshake), home, stream 100 waypoints,
//! the host-side refusals, pacing at the baud rate, both completion rules,
//! both prompt behaviours and a requested halt.

use std::time::{Duration, Instant};

use crate::common::*;
use visroad_crs::aci::Variant;
use visroad_crs::sim::PromptMode;
use visroad_crs::{
    AciMode, Arm, ArmError, Completion, LimitError, Percent, Progress, PulseTable, State, Waypoint,
};

/// Small moves around a home pose, deterministic.
fn waypoints(n: usize) -> Vec<Waypoint> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            Waypoint::new(vec![
                3.0 * (t * 0.3).sin(),
                2.0 * (t * 0.5).cos() - 2.0,
                -1.5 * (t * 0.7).sin(),
                0.0,
                10.0 + (t * 0.2).sin(),
                0.0,
            ])
        })
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn connect_home_and_stream_100_waypoints() {
    let mut sim = sim_settings();
    sim.start_homed = false;
    sim.start_deg = vec![1.0, -2.0, 3.0, 0.0, 5.0, 0.0];
    sim.home_deg = vec![0.0; 6];
    let mut rig = Rig::new(sim, driver_settings());
    let info = rig.arm.connect().unwrap();
    assert_eq!(info.state, State::NotHomed);
    assert!(info.echo && !info.via_aci);
    assert!((info.position.joints_deg[2] - 3.0).abs() < 0.011);

    // Not homed: refused before anything is sent.
    let before = rig.sent_lines().len();
    let wp = Waypoint::new(vec![0.0; 6]);
    assert_eq!(rig.arm.move_to(&wp), Err(ArmError::NotHomed));
    assert_eq!(rig.sent_lines().len(), before);

    let home = rig.arm.home().unwrap();
    assert_eq!(rig.arm.state(), State::Idle);
    assert!(max_diff(&home.joints_deg, &[0.0; 6]) < 0.011);
    assert!(rig.arm.status().unwrap().is_homed());

    let wps = waypoints(100);
    let mut reached = Vec::new();
    let mut accepted = 0;
    let t0 = Instant::now();
    let report = rig
        .arm
        .stream(&wps, &mut |p: Progress| match p {
            Progress::Reached {
                index, position, ..
            } => reached.push((index, position)),
            Progress::Accepted { .. } => accepted += 1,
            Progress::Failed { error, .. } => panic!("{error}"),
            _ => {}
        })
        .unwrap();
    let took = t0.elapsed();
    assert_eq!(report.reached, 100);
    assert_eq!(accepted, 100);
    assert_eq!(reached.len(), 100);
    let tol = driver_settings().tolerance_deg;
    for (i, (index, pos)) in reached.iter().enumerate() {
        assert_eq!(*index, i);
        assert!(
            max_diff(&pos.joints_deg, &wps[i].joints_deg) <= tol,
            "waypoint {i}: {pos:?}"
        );
    }
    assert!(report.max_error_deg <= tol);
    // The true arm is where the last waypoint is.
    let truth = rig.handle().joints_deg();
    assert!(max_diff(&truth, &wps[99].joints_deg) <= tol, "{truth:?}");
    // One POINT and one MOVE per waypoint, each once, nothing relative.
    let log = rig.handle().received();
    assert_eq!(executed(&log, "MOVE").len(), 100);
    assert_eq!(executed(&log, "POINT").len(), 100);
    assert_sane(&rig);
    eprintln!("100 waypoints at {BAUD} baud took {took:?}");
}

#[test]
fn connects_through_either_aci_handshake() {
    for (reply, mode) in [
        (Variant::S4, AciMode::Auto),
        (Variant::S5, AciMode::Auto),
        (Variant::S5, AciMode::S5),
        (Variant::S4, AciMode::S4),
    ] {
        let mut sim = sim_settings();
        sim.start_in_aci = true;
        sim.aci_reply = reply;
        let mut d = driver_settings();
        d.aci = mode;
        let mut rig = Rig::new(sim, d);
        let info = rig
            .arm
            .connect()
            .unwrap_or_else(|e| panic!("{reply:?}/{mode:?}: {e}"));
        assert!(info.via_aci, "{reply:?}/{mode:?}");
        assert_eq!(info.state, State::Idle);
        rig.arm.move_to(&Waypoint::new(vec![1.0; 6])).unwrap();
    }
    // With the handshake off, a controller in ACI mode never gives a prompt.
    let mut sim = sim_settings();
    sim.start_in_aci = true;
    let mut d = driver_settings();
    d.aci = AciMode::Off;
    let mut rig = Rig::new(sim, d);
    assert_eq!(rig.arm.connect().unwrap_err(), ArmError::NoPrompt);
    assert_eq!(rig.arm.state(), State::Disconnected);
}

#[test]
fn targets_outside_limits_are_refused_before_anything_is_sent() {
    let mut rig = Rig::new(sim_settings(), driver_settings());
    rig.connect();
    rig.arm.position().unwrap();
    let before = rig.sent_lines();
    let err = rig
        .arm
        .move_to(&Waypoint::new(vec![0.0, 95.0, 0.0, 0.0, 0.0, 0.0]))
        .unwrap_err();
    assert!(
        matches!(err, ArmError::Limit(LimitError::Outside { joint: 1, .. })),
        "{err}"
    );
    assert!(err.is_bad_input());
    let mut wps = waypoints(5);
    wps[3].joints_deg[0] = -176.0;
    let err = rig.arm.stream(&wps, &mut |_: Progress| {}).unwrap_err();
    assert!(
        matches!(err, ArmError::Limit(LimitError::Outside { joint: 0, .. })),
        "{err}"
    );
    let err = rig.arm.move_to(&Waypoint::new(vec![0.0; 5])).unwrap_err();
    assert!(matches!(
        err,
        ArmError::Limit(LimitError::Count {
            got: 5,
            expected: 6
        })
    ));
    let err = rig
        .arm
        .move_to(&Waypoint::new(vec![f64::NAN; 6]))
        .unwrap_err();
    assert!(err.is_bad_input());
    let fast = Waypoint {
        joints_deg: vec![0.0; 6],
        speed: Percent::new(100),
    };
    let mut capped = driver_settings();
    capped.max_speed = Percent::new(30).unwrap();
    let mut rig2 = Rig::new(sim_settings(), capped);
    rig2.connect();
    assert!(matches!(
        rig2.arm.move_to(&fast),
        Err(ArmError::SpeedCap {
            asked: 100,
            max: 30
        })
    ));
    assert_eq!(rig.sent_lines(), before, "something was sent");
    assert_eq!(rig.arm.state(), State::Idle);
}

#[test]
fn a_stale_position_is_refused() {
    let mut d = driver_settings();
    d.position_max_age = Duration::from_millis(50);
    let mut rig = Rig::new(sim_settings(), d);
    rig.connect();
    std::thread::sleep(Duration::from_millis(80));
    let wp = Waypoint::new(vec![1.0; 6]);
    assert_eq!(rig.arm.move_to(&wp), Err(ArmError::StalePosition));
    rig.arm.position().unwrap();
    rig.arm.move_to(&wp).unwrap();
}

#[test]
fn bytes_take_their_time_at_the_baud_rate() {
    let mut sim = sim_settings();
    sim.baud = 9600;
    let mut d = driver_settings();
    d.baud = 9600;
    d.query_timeout = Duration::from_secs(1);
    let mut rig = Rig::new(sim, d);
    rig.connect();
    // W2 out (3 bytes) and back (~400 bytes): 10 bits a byte at 9600 baud.
    let t = Instant::now();
    rig.arm.position().unwrap();
    let took = t.elapsed().as_secs_f64();
    let wire = 403.0 * 10.0 / 9600.0;
    assert!(
        took >= wire * 0.95 && took < wire + 0.25,
        "W2 took {took:.3} s, wire time {wire:.3} s"
    );
}

#[test]
fn pulse_table_mismatch_refuses_motion() {
    let mut sim = sim_settings();
    sim.model.pulses =
        PulseTable::new(vec![200.0, -100.0, 100.0, 50.0, 50.0, 25.0], vec![]).unwrap();
    sim.start_deg = vec![10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut rig = Rig::new(sim, driver_settings());
    let err = rig.arm.connect().unwrap_err();
    let ArmError::PulseTable {
        joint: 0,
        measured_ppd,
        ..
    } = err
    else {
        panic!("{err}");
    };
    assert!((measured_ppd - 200.0).abs() < 0.5, "{measured_ppd}");
    assert_eq!(rig.arm.state(), State::Fault(None));
    assert!(rig.arm.move_to(&Waypoint::new(vec![0.0; 6])).is_err());
    assert!(executed(&rig.handle().received(), "MOVE").is_empty());
}

#[test]
fn prompt_on_finish_and_done_flags_both_complete() {
    for (prompt, completion) in [
        (PromptMode::OnFinish, Completion::StableW2),
        (PromptMode::OnAccept, Completion::DoneFlags),
        (PromptMode::OnFinish, Completion::DoneFlags),
    ] {
        let mut sim = sim_settings();
        sim.prompt = prompt;
        let mut d = driver_settings();
        d.completion = completion;
        let mut rig = Rig::new(sim, d);
        rig.connect();
        let wps = waypoints(10);
        let r = rig.arm.stream(&wps, &mut |_: Progress| {}).unwrap();
        assert_eq!(r.reached, 10, "{prompt:?}/{completion:?}");
        assert!(max_diff(&rig.handle().joints_deg(), &wps[9].joints_deg) <= 0.1);
        assert_eq!(rig.arm.ready().unwrap().joints_deg.len(), 6);
        assert!(max_diff(&rig.handle().joints_deg(), &[0.0; 6]) <= 0.1);
    }
}

#[test]
fn a_requested_halt_stops_the_move() {
    for prompt in [PromptMode::OnAccept, PromptMode::OnFinish] {
        let mut sim = sim_settings();
        sim.prompt = prompt;
        let mut d = driver_settings();
        d.speed = Percent::new(10).unwrap();
        let mut rig = Rig::new(sim, d);
        rig.connect();
        let signal = rig.arm.halt_signal();
        let far = Waypoint::new(vec![90.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let raiser = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(150));
            signal.raise();
        });
        let err = rig.arm.move_to(&far).unwrap_err();
        raiser.join().unwrap();
        assert_eq!(err, ArmError::HaltRequested, "{prompt:?}");
        assert_eq!(rig.arm.state(), State::Halted);
        std::thread::sleep(Duration::from_millis(100));
        let j0 = rig.handle().joints_deg()[0];
        assert!(j0 > 1.0 && j0 < 80.0, "{prompt:?}: the arm went on to {j0}");
        assert!(rig.handle().joint_state().done.iter().all(|&d| d));
        assert_halted(&rig);
        // After a halt: motion needs a fresh reading, which resynchronises.
        assert_eq!(
            rig.arm.move_to(&far),
            Err(ArmError::NotReady(State::Halted))
        );
        rig.arm.position().unwrap();
        assert_eq!(rig.arm.state(), State::Idle);
    }
}

#[test]
fn a_controller_without_echo_is_detected_and_driven() {
    let mut sim = sim_settings();
    sim.echo = false;
    let mut rig = Rig::new(sim, driver_settings());
    let info = rig.arm.connect().unwrap();
    assert!(!info.echo);
    let wps = waypoints(5);
    assert_eq!(
        rig.arm.stream(&wps, &mut |_: Progress| {}).unwrap().reached,
        5
    );
    assert!(max_diff(&rig.handle().joints_deg(), &wps[4].joints_deg) <= 0.1);
}
