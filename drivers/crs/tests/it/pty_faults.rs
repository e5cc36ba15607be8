//! Every injected fault ends in a clear error and a `HALT` (or a closed
//! port), never a retried move, never a point outside the limits.

use std::time::{Duration, Instant};

use crate::common::*;
use visroad_crs::codec::Command;
use visroad_crs::sim::{EstopOutput, Fault, PromptMode, SimSettings, Trigger};
use visroad_crs::{Arm, ArmError, Beat, DriverSettings, JointSpec, Progress, State, Waypoint};

/// Moves long enough (at 10% speed) that a fault lands mid-motion.
fn slow() -> DriverSettings {
    let mut d = driver_settings();
    d.speed = visroad_crs::Percent::new(10).unwrap();
    d
}

fn wps(n: usize) -> Vec<Waypoint> {
    (0..n)
        .map(|i| {
            Waypoint::new(vec![
                4.0 * ((i % 2) as f64 * 2.0 - 1.0),
                0.0,
                0.0,
                0.0,
                5.0,
                0.0,
            ])
        })
        .collect()
}

/// Streams, expecting failure; returns the error and the events seen.
fn stream_fails(rig: &mut Rig, n: usize) -> (ArmError, Vec<Progress>) {
    let mut events = Vec::new();
    let err = rig
        .arm
        .stream(&wps(n), &mut |p: Progress| events.push(p))
        .expect_err("the stream should fail");
    match events.last() {
        Some(Progress::Failed { error, .. }) => assert_eq!(error, &err),
        other => panic!("last event {other:?}"),
    }
    (err, events)
}

fn connected(sim: SimSettings, d: DriverSettings) -> Rig {
    let mut rig = Rig::new(sim, d);
    rig.connect();
    rig
}

#[test]
fn estop_mid_move_with_an_error_line() {
    for prompt in [PromptMode::OnAccept, PromptMode::OnFinish] {
        let mut sim = sim_settings();
        sim.prompt = prompt;
        let mut rig = connected(sim, slow());
        rig.handle().schedule(
            Trigger::after("MOVE", 2, Duration::from_millis(30)),
            Fault::EStop,
        );
        let (err, _) = stream_fails(&mut rig, 5);
        let ArmError::Controller { error, .. } = &err else {
            panic!("{prompt:?}: {err}");
        };
        assert_eq!(error.code, 99, "{err}");
        assert_eq!(rig.arm.state(), State::Fault(Some(99)));
        assert_eq!(executed(&rig.handle().received(), "MOVE").len(), 2);
        assert_halted(&rig);
        // The fault stays visible: the arm is limp, nothing moves.
        rig.arm.position().unwrap();
        assert_eq!(rig.arm.state(), State::Limp);
        assert_eq!(rig.arm.move_to(&wps(1)[0]), Err(ArmError::Limp));
    }
}

#[test]
fn silent_estop_is_found_by_status() {
    let mut sim = sim_settings();
    sim.estop_output = EstopOutput::Silent;
    let mut rig = connected(sim, slow());
    rig.handle().schedule(
        Trigger::after("MOVE", 1, Duration::from_millis(30)),
        Fault::EStop,
    );
    let (err, _) = stream_fails(&mut rig, 3);
    assert_eq!(err, ArmError::Limp);
    assert_eq!(rig.arm.state(), State::Limp);
    assert_halted(&rig);
}

#[test]
fn dropped_bytes() {
    let mut rig = connected(sim_settings(), driver_settings());
    rig.handle().schedule(
        Trigger::after("MOVE", 3, Duration::ZERO),
        Fault::DropBytes(0.02),
    );
    let (err, _) = stream_fails(&mut rig, 50);
    assert!(
        matches!(
            err,
            ArmError::Timeout { .. }
                | ArmError::Reply { .. }
                | ArmError::Echo { .. }
                | ArmError::PulseTable { .. }
        ),
        "{err}"
    );
    assert_halted(&rig);
}

#[test]
fn garbled_output() {
    let mut rig = connected(sim_settings(), driver_settings());
    rig.handle().schedule(
        Trigger::after("MOVE", 2, Duration::ZERO),
        Fault::GarbleOutput(0.01),
    );
    let (err, _) = stream_fails(&mut rig, 50);
    assert!(!err.is_bad_input(), "{err}");
    assert!(!matches!(err, ArmError::Limit(_)), "{err}");
    assert_halted(&rig);
}

#[test]
fn garbled_input_is_caught_by_the_echo_before_moving() {
    let mut rig = connected(sim_settings(), driver_settings());
    rig.handle().schedule(
        Trigger::after("MOVE", 2, Duration::ZERO),
        Fault::GarbleInput(0.05),
    );
    let (err, _) = stream_fails(&mut rig, 60);
    // A garbled echo, the controller's error to a garbled line, or a line
    // whose CR was garbled (it never ends, so no prompt comes).
    assert!(
        matches!(
            err,
            ArmError::Echo { .. } | ArmError::Controller { .. } | ArmError::Timeout { .. }
        ),
        "{err}"
    );
    // The driver sends MOVE only for a point it has just sent.
    let sent: Vec<Command> = rig
        .sent_lines()
        .iter()
        .filter_map(|l| Command::parse(l).ok())
        .collect();
    for (k, c) in sent.iter().enumerate() {
        if let Command::Move(name) = c {
            assert!(
                matches!(&sent[..k].last(), Some(Command::Point { name: n, .. }) if n == name),
                "MOVE {name} does not follow its POINT: {sent:?}"
            );
        }
    }
    // Whatever the controller received garbled, it never moved to a point
    // the driver did not define: every MOVE it executed names either a
    // point it never saw defined (it refuses those with `NO POINT`, and
    // nothing moves; e.g. `MOVE #WP004` garbled into `MOVE #WP204`) or one
    // whose last POINT before it, as the controller read it
    // (case-insensitively, so a letter flipped to lower case is the same
    // command), is one the driver sent.
    let log = rig.handle().received();
    let mut moves = 0;
    for (k, m) in log.iter().enumerate().filter(|(_, r)| r.executed) {
        let Some(Command::Move(name)) = &m.command else {
            continue;
        };
        moves += 1;
        let def = log[..k]
            .iter()
            .rev()
            .filter(|r| r.executed)
            .find_map(|r| match &r.command {
                Some(c @ Command::Point { name: n, .. }) if n == name => Some((c, &r.line)),
                _ => None,
            });
        if let Some((c, line)) = def {
            assert!(sent.contains(c), "moved to a garbled point: {line}");
        }
    }
    assert!(moves >= 2, "the fault fires after the second MOVE: {moves}");
    assert_sane(&rig);
}

#[test]
fn silence_leaves_the_link_disconnected_after_halt_retries() {
    let mut rig = connected(sim_settings(), slow());
    rig.handle().schedule(
        Trigger::after("MOVE", 2, Duration::from_millis(10)),
        Fault::Silence,
    );
    let (err, _) = stream_fails(&mut rig, 5);
    assert!(matches!(err, ArmError::Timeout { .. }), "{err}");
    assert_eq!(rig.arm.state(), State::Disconnected);
    // The HALT went out; the silent controller read it.
    let log = rig.handle().received();
    assert_eq!(
        log.last().map(|r| (r.line.as_str(), r.executed)),
        Some(("HALT", false))
    );
    assert_halted(&rig);
    assert!(matches!(
        rig.arm.position(),
        Err(ArmError::NotReady(State::Disconnected))
    ));
}

#[test]
fn unsolicited_lines() {
    let mut rig = connected(sim_settings(), slow());
    rig.handle().schedule(
        Trigger::after("MOVE", 2, Duration::from_millis(20)),
        Fault::Unsolicited("AXIS 3 FOLLOWING ERROR WARNING".into()),
    );
    let (err, events) = stream_fails(&mut rig, 5);
    assert_eq!(
        err,
        ArmError::Unsolicited(vec!["AXIS 3 FOLLOWING ERROR WARNING".into()])
    );
    assert!(events.iter().any(|e| matches!(e, Progress::Unsolicited(_))));
    assert_halted(&rig);

    // Configured to carry on, the line is reported and the stream completes.
    let mut d = driver_settings();
    d.halt_on_unsolicited = false;
    let mut rig = connected(sim_settings(), d);
    rig.handle().schedule(
        Trigger::after("MOVE", 2, Duration::ZERO),
        Fault::Unsolicited("HELLO".into()),
    );
    let mut seen = Vec::new();
    rig.arm
        .stream(&wps(4), &mut |p: Progress| {
            if let Progress::Unsolicited(l) = p {
                seen.extend(l);
            }
        })
        .unwrap();
    assert_eq!(seen, vec!["HELLO".to_string()]);
}

#[test]
fn slow_prompts() {
    // Slower than usual but within the deadline: works.
    let mut rig = connected(sim_settings(), driver_settings());
    rig.handle()
        .inject(Fault::SlowPrompt(Duration::from_millis(100)));
    rig.arm.position().unwrap();
    rig.arm.stream(&wps(2), &mut |_: Progress| {}).unwrap();
    // Beyond it: a timeout, a HALT (which times out too, so the port closes).
    rig.handle()
        .inject(Fault::SlowPrompt(Duration::from_secs(2)));
    let err = rig.arm.position().unwrap_err();
    assert!(
        matches!(err, ArmError::Timeout { ref command, .. } if command == "W2"),
        "{err}"
    );
    assert_halted(&rig);
}

#[test]
fn the_driver_beats_while_it_waits_for_a_slow_reply() {
    let mut d = driver_settings();
    d.query_timeout = Duration::from_secs(2);
    let mut rig = connected(sim_settings(), d);
    let beats = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let b = beats.clone();
    rig.arm.set_beat(Beat::new(move || {
        b.lock().unwrap().push(Instant::now());
    }));
    rig.handle()
        .inject(Fault::SlowPrompt(Duration::from_millis(800)));
    let start = Instant::now();
    rig.arm.position().unwrap();
    let end = Instant::now();
    let mut at = vec![start];
    at.extend(beats.lock().unwrap().iter().copied());
    at.push(end);
    let gap = at.windows(2).map(|w| w[1] - w[0]).max().unwrap();
    assert!(
        end - start >= Duration::from_millis(800),
        "the reply was held back"
    );
    // Without beats inside the wait the gap would be the whole 800 ms.
    assert!(gap < Duration::from_millis(300), "no beat for {gap:?}");
}

#[test]
fn losing_the_home_mid_stream() {
    let mut rig = connected(sim_settings(), driver_settings());
    rig.handle()
        .schedule(Trigger::after("MOVE", 3, Duration::ZERO), Fault::NotHomed);
    let (err, _) = stream_fails(&mut rig, 10);
    let ArmError::Controller { command, error } = &err else {
        panic!("{err}");
    };
    assert_eq!((command.as_str(), error.code), ("MOVE #WP004", 53));
    assert_halted(&rig);
    rig.arm.position().unwrap();
    assert_eq!(rig.arm.state(), State::NotHomed);
}

#[test]
fn a_controller_limit_error_halts() {
    // The controller's limits are narrower than the host's.
    let mut sim = sim_settings();
    sim.model.joints[0] = JointSpec {
        min_deg: -2.0,
        max_deg: 2.0,
        ..sim.model.joints[0].clone()
    };
    let mut rig = connected(sim, driver_settings());
    let (err, _) = stream_fails(&mut rig, 3);
    let ArmError::Controller { error, .. } = &err else {
        panic!("{err}");
    };
    assert_eq!(error.code, 61);
    assert_halted(&rig);
}

#[test]
fn a_reply_late_past_its_timeout_is_recognised_and_the_link_recovers_by_itself() {
    let mut rig = connected(sim_settings(), driver_settings());
    // The W2 reply comes 0.5 s after its 0.3 s timeout, after the HALT was sent.
    rig.handle()
        .inject(Fault::LatePromptOnce(Duration::from_millis(800)));
    let err = rig.arm.position().unwrap_err();
    assert!(
        matches!(err, ArmError::Timeout { ref command, .. } if command == "W2"),
        "{err}"
    );
    assert_eq!(
        rig.arm.state(),
        State::Halted,
        "the late W2 echo is not taken for a garbled HALT echo; sent {:?}, received {:?}",
        rig.sent_lines(),
        {
            let log = rig.handle().received();
            let t0 = log[5].at;
            log.iter()
                .skip(5)
                .map(|r| (r.line.clone(), r.at.duration_since(t0)))
                .collect::<Vec<_>>()
        }
    );
    assert_halted(&rig);
    rig.arm.position().unwrap();
    rig.arm.stream(&wps(2), &mut |_: Progress| {}).unwrap();
    assert_eq!(rig.arm.state(), State::Idle);
}

#[test]
fn a_halt_cuts_a_query_short_and_is_on_the_line_at_once() {
    let mut d = driver_settings();
    // Room for the HALT's own slow prompt.
    d.query_timeout = Duration::from_secs(1);
    let mut rig = connected(sim_settings(), d);
    rig.handle()
        .inject(Fault::SlowPrompt(Duration::from_millis(250)));
    let halt = rig.arm.halt_signal();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(60));
        halt.raise();
        std::time::Instant::now()
    });
    let err = rig.arm.position().unwrap_err();
    let raised = raiser.join().unwrap();
    assert_eq!(err, ArmError::HaltRequested);
    let log = rig.handle().received();
    let sent = log
        .iter()
        .find(|r| r.line == "HALT")
        .expect("HALT reached the controller");
    let after = sent.arrived.saturating_duration_since(raised);
    assert!(
        after < Duration::from_millis(50),
        "HALT {after:?} after the request"
    );
    rig.handle().inject(Fault::Clear);
    rig.arm.position().unwrap();
    assert_eq!(rig.arm.state(), State::Idle);
}
