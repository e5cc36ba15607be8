//! A simulated CRS C500 controller speaking Profile N on the master end of
//! a pseudo-terminal, for tests, the demo and dry runs. Start it with
//! [`SimController::start`] (or [`SimController::pair`], which also makes
//! the pty) and point the driver, `screen`, or the daemon at the slave end.
//!
//! Where the protocol note marks a behaviour unknown, the simulator makes
//! a documented, configurable choice (assumptions to confirm on hardware):
//! whether the prompt returns when a move is accepted or when it ends
//! ([`PromptMode`]), what an e-stop prints ([`EstopOutput`]), the invented
//! error codes in [`crate::fixtures::errors`], a typed-ahead `HALT` acting
//! while the prompt is held, and `NOLIMP` clearing an e-stop.

mod aci;
mod faults;
mod joints;
mod line;
mod machine;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use serialport::TTYPort;

pub use faults::{Fault, Trigger};
pub use machine::Received;

use crate::aci::Variant;
use crate::model::ArmModel;
use crate::transport::TransportError;
use crate::units::Percent;
use line::lock;
use machine::Machine;

/// When the prompt comes back after a motion command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptMode {
    /// At once: the prompt means "accepted" (the note's assumption).
    OnAccept,
    /// Only when the motion has ended.
    OnFinish,
}

/// What an e-stop prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstopOutput {
    /// `099-EMERGENCY STOP.` and a fresh prompt, unasked.
    ErrorLine,
    /// Nothing: only `STATUS` (LIMP Y) and `W2` (stopped) show it.
    Silent,
}

/// World coordinates (X, Y, Z in mm, three rotations in degrees) for joint
/// angles: the simulator knows no kinematics, its user may lend some.
pub type WorldFn = Arc<dyn Fn(&[f64]) -> [f64; 6] + Send + Sync>;

/// How the simulated controller behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Pacing of every byte, both ways.
    pub baud: u32,
    /// The controller's joint limits, speeds, pulse table and READY pose.
    pub model: ArmModel,
    /// Where `HOME` takes the arm, degrees.
    pub home_deg: Vec<f64>,
    /// Where the arm is at power-up, degrees.
    pub start_deg: Vec<f64>,
    /// `SPEED` at power-up.
    pub speed: Percent,
    pub echo: bool,
    pub prompt: PromptMode,
    pub estop_output: EstopOutput,
    pub start_homed: bool,
    pub start_limp: bool,
    /// Start in ACI mode: only the handshake gets a terminal.
    pub start_in_aci: bool,
    /// Which capture's reply bytes the handshake answers with.
    pub aci_reply: Variant,
    /// `RAPL-II Version <version>     <robot>` in `STATUS`.
    pub version: String,
    pub robot: String,
    /// `MAX LINEAR SPEED:` in `STATUS`, mm/s.
    pub max_linear_speed: f64,
    /// Seed of the byte faults' randomness.
    pub seed: u64,
}

impl SimSettings {
    /// A homed, powered controller in terminal mode with echo on, the
    /// prompt on accept, e-stops printed, at the READY pose.
    pub fn new(baud: u32, model: ArmModel) -> Self {
        Self {
            baud,
            home_deg: model.ready_deg.clone(),
            start_deg: model.ready_deg.clone(),
            model,
            speed: Percent::new(50).expect("static"),
            echo: true,
            prompt: PromptMode::OnAccept,
            estop_output: EstopOutput::ErrorLine,
            start_homed: true,
            start_limp: false,
            start_in_aci: false,
            aci_reply: Variant::S4,
            version: "2.60".into(),
            robot: "SIM Robot".into(),
            max_linear_speed: 508.0,
            seed: 1,
        }
    }
}

/// The true state of the simulated arm.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// Every axis, degrees.
    pub joints_deg: Vec<f64>,
    /// Each axis's `DONE` flag.
    pub done: Vec<bool>,
    pub homed: bool,
    pub limp: bool,
}

/// A cheap, cloneable view of a running simulated controller: its true
/// joint state (for a simulated camera), what it received, and faults.
#[derive(Clone)]
pub struct SimHandle(Arc<Mutex<Machine>>);

impl SimHandle {
    /// The arm's joint angles now, degrees.
    pub fn joints_deg(&self) -> Vec<f64> {
        lock(&self.0).joints_deg(Instant::now())
    }

    pub fn joint_state(&self) -> JointState {
        let m = lock(&self.0);
        let now = Instant::now();
        JointState {
            joints_deg: m.joints_deg(now),
            done: m.done(now),
            homed: m.homed(),
            limp: m.limp(),
        }
    }

    /// Every line received so far, in order.
    pub fn received(&self) -> Vec<Received> {
        lock(&self.0).log().to_vec()
    }

    /// Applies a fault now.
    pub fn inject(&self, fault: Fault) {
        lock(&self.0).apply(fault, Instant::now());
    }

    /// Applies a fault when `trigger` fires.
    pub fn schedule(&self, trigger: Trigger, fault: Fault) {
        lock(&self.0).schedule(trigger, fault);
    }
}

/// A running simulated controller; stops its thread when dropped.
pub struct SimController {
    handle: SimHandle,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl SimController {
    /// Runs the controller on `master` (one end of a pty pair).
    pub fn start(master: TTYPort, settings: SimSettings, world: Option<WorldFn>) -> Self {
        let (baud, seed) = (settings.baud, settings.seed);
        let machine = Arc::new(Mutex::new(Machine::new(settings, world, Instant::now())));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (machine, stop) = (machine.clone(), stop.clone());
            std::thread::Builder::new()
                .name("crs-sim".into())
                .spawn(move || line::run(master, machine, stop, baud, seed))
                .expect("spawning a thread")
        };
        Self {
            handle: SimHandle(machine),
            stop,
            thread: Some(thread),
        }
    }

    /// Makes a pty pair, runs the controller on the master and returns the
    /// slave end (its `name()` is the `/dev/pts/N` path).
    pub fn pair(
        settings: SimSettings,
        world: Option<WorldFn>,
    ) -> Result<(Self, TTYPort), TransportError> {
        let (master, slave) =
            TTYPort::pair().map_err(|e| TransportError::Io(format!("making a pty pair: {e}")))?;
        Ok((Self::start(master, settings, world), slave))
    }

    pub fn handle(&self) -> SimHandle {
        self.handle.clone()
    }
}

impl Drop for SimController {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
