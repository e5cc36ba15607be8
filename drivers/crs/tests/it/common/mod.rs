//! Shared set-up of the pty integration tests: a small fast arm, a
//! simulated controller on a pty pair, a driver whose sent bytes are
//! tapped, and the checks every fault test makes.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use visroad_crs::codec::Command;
use visroad_crs::sim::{Received, SimController, SimHandle, SimSettings};
use visroad_crs::{
    Arm, ArmModel, CrsArm, Direction, DriverSettings, JointSpec, Percent, PulseTable,
    SerialTransport, Tap, TapSink,
};

/// Fast enough that pacing costs little; pacing itself is tested at 9600.
pub const BAUD: u32 = 460_800;

/// `TTYPort::pair()` is not thread-safe (serialport's own tests say so).
static PAIR: Mutex<()> = Mutex::new(());

/// A 6-axis arm with A465-like limits, quick joints and 100 pulses/deg.
pub fn model() -> ArmModel {
    let limits = [175.0, 90.0, 110.0, 180.0, 105.0, 180.0];
    let joints = limits
        .iter()
        .enumerate()
        .map(|(k, &l)| JointSpec {
            name: format!("j{k}"),
            min_deg: -l,
            max_deg: l,
            max_speed_deg_s: 360.0,
            max_accel_deg_s2: 5000.0,
        })
        .collect();
    let table = PulseTable::new(vec![100.0, -100.0, 100.0, 50.0, 50.0, 25.0], vec![]).unwrap();
    ArmModel::new(joints, table, vec![0.0; 6]).unwrap()
}

pub fn sim_settings() -> SimSettings {
    let mut s = SimSettings::new(BAUD, model());
    s.speed = Percent::new(100).unwrap();
    s
}

/// Short timeouts so failures end quickly; full speed allowed.
pub fn driver_settings() -> DriverSettings {
    let mut d = DriverSettings::profile_n(BAUD);
    d.speed = Percent::new(100).unwrap();
    d.max_speed = Percent::new(100).unwrap();
    d.min_poll = Duration::from_millis(5);
    d.probe_timeout = Duration::from_millis(200);
    d.handshake_step = Duration::from_millis(200);
    d.query_timeout = Duration::from_millis(300);
    d.config_timeout = Duration::from_millis(500);
    d.home_timeout = Duration::from_secs(5);
    d.deadline.slack = Duration::from_millis(500);
    d.position_max_age = Duration::from_secs(1);
    d
}

/// Collects the bytes the driver sends.
struct SentBytes(Arc<Mutex<Vec<u8>>>);

impl TapSink for SentBytes {
    fn bytes(&self, dir: Direction, bytes: &[u8]) {
        if dir == Direction::Sent {
            self.0.lock().unwrap().extend_from_slice(bytes);
        }
    }
}

pub struct Rig {
    pub sim: SimController,
    pub arm: CrsArm<Tap<SerialTransport>>,
    pub sent: Arc<Mutex<Vec<u8>>>,
}

impl Rig {
    pub fn new(sim: SimSettings, driver: DriverSettings) -> Self {
        Self::with_model(sim, driver, model())
    }

    pub fn with_model(sim: SimSettings, driver: DriverSettings, host: ArmModel) -> Self {
        let (sim, slave) = {
            let _guard = PAIR.lock().unwrap_or_else(|p| p.into_inner());
            SimController::pair(sim, None).unwrap()
        };
        let sent = Arc::new(Mutex::new(Vec::new()));
        let tap = Tap::new(
            SerialTransport::from_port(slave, Duration::from_millis(500)),
            Box::new(SentBytes(sent.clone())),
        );
        Self {
            sim,
            arm: CrsArm::new(tap, host, driver),
            sent,
        }
    }

    pub fn handle(&self) -> SimHandle {
        self.sim.handle()
    }

    /// The command lines the driver sent (terminal mode; ACI bytes skipped).
    pub fn sent_lines(&self) -> Vec<String> {
        let bytes = self.sent.lock().unwrap().clone();
        bytes
            .split(|&b| b == b'\r')
            .map(|l| {
                l.iter()
                    .filter(|b| (0x20..0x7f).contains(*b))
                    .map(|&b| b as char)
                    .collect()
            })
            .collect()
    }

    pub fn connect(&mut self) {
        self.arm.connect().unwrap();
    }
}

/// Lines the controller executed whose word is `word`.
pub fn executed<'a>(log: &'a [Received], word: &str) -> Vec<&'a Received> {
    log.iter()
        .filter(|r| r.executed && r.line.split_whitespace().next() == Some(word))
        .collect()
}

/// The checks every fault ends with: `HALT` sent after the last command
/// that failed (or the port closed), and [`assert_sane`].
pub fn assert_halted(rig: &Rig) {
    let lines = rig.sent_lines();
    let halted = lines
        .iter()
        .rev()
        .find(|l| !l.is_empty())
        .map(String::as_str)
        == Some("HALT");
    assert!(
        halted || rig.arm.state() == visroad_crs::State::Disconnected,
        "the last line sent is no HALT and the port is still open: {lines:?}"
    );
    assert_sane(rig);
}

/// No motion command sent twice, no relative move at all, every point sent
/// inside the host's limits, and the true arm inside them too.
pub fn assert_sane(rig: &Rig) {
    let lines = rig.sent_lines();
    let moves: Vec<&String> = lines.iter().filter(|l| l.starts_with("MOVE")).collect();
    let mut unique = moves.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        moves.len(),
        "a MOVE was sent twice: {moves:?}"
    );
    assert!(!lines.iter().any(|l| l.starts_with("JOINT")), "{lines:?}");
    let host = model();
    for l in &lines {
        if let Ok(Command::Point { pulses, .. }) = Command::parse(l) {
            let p: Vec<i64> = pulses.iter().map(|p| p.0).collect();
            host.check(&host.pulses.to_degrees(&p))
                .unwrap_or_else(|e| panic!("{l}: {e}"));
        }
    }
    let true_joints = rig.handle().joints_deg();
    host.check(&true_joints).unwrap();
}
