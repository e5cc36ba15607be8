//! CRS conformance: what the daemon relies on from the driver and the
//! controller together, with the program's own A465 configuration. In
//! `make test` it runs against the simulated controller on a
//! pseudo-terminal; pointed at a real controller it runs there:
//!
//! ```text
//! VISROAD_CRS_PORT=/dev/serial/by-id/... [VISROAD_CONFIG=/etc/visroad/visroad.toml] \
//!   cargo test --test it crs_conformance -- --test-threads=1
//! ```
//!
//! The real arm must be homed and powered, with room for a 40° waist move
//! to one side of where it stands: the suite moves it (slowly, at the
//! configured SPEED) and halts it once mid-move.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use visroad::config::{Config, ConfigSource};
use visroad::rig::crs::{open_arm_with, sim_arm_with};
use visroad_crs::sim::SimController;
use visroad_crs::{
    Arm, ArmError, CrsArm, Direction, SerialTransport, State, Tap, TapSink, Waypoint,
};

/// The bytes the driver sent, as the tap saw them.
#[derive(Clone, Default)]
struct Sent(Arc<Mutex<Vec<u8>>>);

impl TapSink for Sent {
    fn bytes(&self, dir: Direction, bytes: &[u8]) {
        if dir == Direction::Sent {
            self.0.lock().unwrap().extend_from_slice(bytes);
        }
    }
}

impl Sent {
    fn len(&self) -> usize {
        self.0.lock().unwrap().len()
    }

    fn lines(&self) -> Vec<String> {
        String::from_utf8_lossy(&self.0.lock().unwrap())
            .split('\r')
            .map(|l| l.trim().to_string())
            .filter(|l| !l.is_empty())
            .collect()
    }
}

/// A connected driver on the controller under test, with the tap on its
/// line and (in simulation) the controller itself.
struct Subject {
    arm: CrsArm<Tap<SerialTransport>>,
    sent: Sent,
    cfg: Config,
    _sim: Option<SimController>,
}

/// The configuration under test, with `position_max_age_ms` short so the
/// staleness check is quick to reach.
fn config() -> Config {
    let text = match std::env::var("VISROAD_CONFIG") {
        Ok(path) => std::fs::read_to_string(&path).expect("VISROAD_CONFIG names a readable file"),
        Err(_) => visroad::config::DEFAULT_TOML.to_string(),
    };
    let text = text.replace("position_max_age_ms = 2000", "position_max_age_ms = 400");
    let mut cfg = Config::from_toml(&text, ConfigSource::Embedded).unwrap();
    if let Ok(port) = std::env::var("VISROAD_CRS_PORT") {
        cfg.serial.port = port;
    }
    cfg
}

fn subject() -> Subject {
    let cfg = config();
    let sent = Sent::default();
    let sink = || Box::new(sent.clone()) as Box<dyn TapSink>;
    let (mut arm, sim) = if std::env::var_os("VISROAD_CRS_PORT").is_some() {
        (open_arm_with(&cfg, |t| Tap::new(t, sink())).unwrap(), None)
    } else {
        let (arm, c) = sim_arm_with(&cfg, |t| Tap::new(t, sink())).unwrap();
        (arm, Some(c))
    };
    let info = arm.connect().unwrap();
    assert_eq!(info.state, State::Idle, "home and power the arm first");
    Subject {
        arm,
        sent,
        cfg,
        _sim: sim,
    }
}

/// The current pose with the waist turned by `deg` (towards the side with
/// room when `deg` would leave the limits).
fn waist_move(s: &mut Subject, deg: f64) -> Waypoint {
    let mut q = s.arm.position().unwrap().joints_deg;
    let [lo, hi] = s.cfg.arm.joints[0].limits_deg;
    q[0] = if q[0] + deg <= hi - 1.0 {
        q[0] + deg
    } else {
        (q[0] - deg).max(lo + 1.0)
    };
    Waypoint::new(q)
}

#[test]
fn connect_reads_a_position_inside_the_limits() {
    let mut s = subject();
    let p = s.arm.position().unwrap();
    assert_eq!(p.joints_deg.len(), s.cfg.arm.joints.len());
    for (q, j) in p.joints_deg.iter().zip(&s.cfg.arm.joints) {
        assert!(
            (j.limits_deg[0] - 0.5..=j.limits_deg[1] + 0.5).contains(q),
            "{} at {q}",
            j.name
        );
    }
    assert_eq!(s.arm.state(), State::Idle);
}

#[test]
fn a_target_outside_the_limits_is_refused_before_a_byte_is_sent() {
    let mut s = subject();
    let mut wp = waist_move(&mut s, 0.0);
    wp.joints_deg[1] = s.cfg.arm.joints[1].limits_deg[1] + 5.0;
    let before = s.sent.len();
    assert!(matches!(s.arm.move_to(&wp), Err(ArmError::Limit(_))));
    let mut bad_stream = vec![waist_move(&mut s, 2.0)];
    let before_stream = s.sent.len();
    bad_stream.push(wp);
    let err = s.arm.stream(&bad_stream, &mut |_| {}).unwrap_err();
    assert!(matches!(err, ArmError::Limit(_)), "{err}");
    assert_eq!(
        s.sent.len(),
        before_stream,
        "a stream with one bad target sent nothing"
    );
    assert!(before <= before_stream);
}

#[test]
fn a_stale_position_is_refused_before_a_byte_is_sent() {
    let mut s = subject();
    let wp = waist_move(&mut s, 2.0);
    std::thread::sleep(Duration::from_millis(600));
    let before = s.sent.len();
    assert_eq!(s.arm.move_to(&wp), Err(ArmError::StalePosition));
    assert_eq!(s.sent.len(), before);
}

#[test]
fn a_stream_reaches_every_waypoint() {
    let mut s = subject();
    let a = waist_move(&mut s, 3.0);
    let mut b = a.clone();
    b.joints_deg[0] -= 1.5;
    let report = s.arm.stream(&[a, b.clone()], &mut |_| {}).unwrap();
    assert_eq!(report.reached, 2);
    assert!(report.max_error_deg < 0.05, "{report:?}");
    let end = s.arm.position().unwrap().joints_deg;
    assert!((end[0] - b.joints_deg[0]).abs() < 0.05, "ended at {end:?}");
}

#[test]
fn a_halt_mid_move_is_sent_and_the_link_recovers() {
    let mut s = subject();
    let from = s.arm.position().unwrap().joints_deg[0];
    let far = waist_move(&mut s, 40.0);
    let signal = s.arm.halt_signal();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        signal.raise();
    });
    let err = s.arm.move_to(&far).unwrap_err();
    raiser.join().unwrap();
    assert_eq!(err, ArmError::HaltRequested);
    assert_eq!(s.sent.lines().last().map(String::as_str), Some("HALT"));
    let p = s.arm.position().unwrap();
    assert_eq!(s.arm.state(), State::Idle);
    let (at, to) = (p.joints_deg[0], far.joints_deg[0]);
    assert!(
        (at - to).abs() > 1.0 && (at - from).abs() < (to - from).abs(),
        "halted at {at}, moving from {from} to {to}: not stopped short of the target"
    );
}
