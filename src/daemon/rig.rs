//! The hardware side of a run: the arm driver and the two cameras, either
//! the real ones (the configured serial port and V4L2 devices) or the
//! simulated ones (the simulated controller on a pseudo-terminal, paced at
//! the baud rate, and the simulator's cameras rendering its true joint
//! state), so the same daemon closes the loop on any machine.

use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use visroad_camera::{CaptureThread, FrameError, FrameSource};
use visroad_crs::serialport::SerialPort as _;
use visroad_crs::sim::{SimController, SimHandle};
use visroad_crs::{Arm, CrsArm, SerialTransport, State};
use visroad_ipc::Mode;

use crate::cli::arm_setup;
use crate::config::Config;
use crate::record::live::open_cameras;
use crate::sim::Renderer;
use crate::sim::camera::{JointsNow, SimCamera};

/// Frames a camera thread holds for the estimator: few, so a slow
/// estimator drops frames instead of working on old ones.
const CAMERA_QUEUE: usize = 2;

/// A driver connected to a controller.
pub type BoxedArm = Box<dyn Arm + Send>;

/// The simulated controller started homed and powered on, with a driver
/// connected to it over the pty.
pub fn sim_arm(cfg: &Config) -> anyhow::Result<(SimController, CrsArm<SerialTransport>)> {
    let mut s = arm_setup::sim_settings(cfg)?;
    s.start_homed = true;
    s.start_limp = false;
    s.start_in_aci = false;
    let (controller, slave) = SimController::pair(s, Some(arm_setup::world(cfg)))?;
    tracing::info!(
        pty = slave.name().unwrap_or_default(),
        "simulated controller"
    );
    let timeout = arm_setup::line_settings(cfg, "").write_timeout;
    let transport = SerialTransport::from_port(slave, timeout);
    let mut arm = CrsArm::new(
        transport,
        arm_setup::arm_model(cfg)?,
        arm_setup::driver_settings(cfg),
    );
    arm.connect()
        .context("connecting to the simulated controller")?;
    Ok((controller, arm))
}

/// The simulator's two cameras rendering `handle`'s joint state at `sim.fps`,
/// each on its own capture thread holding at most `queue` frames.
pub fn sim_cameras(
    cfg: &Config,
    handle: &SimHandle,
    queue: usize,
) -> Result<[CaptureThread; 2], FrameError> {
    let renderer = Arc::new(Renderer::new(cfg));
    let handle = handle.clone();
    let joints: JointsNow = Arc::new(move || handle.joints_deg());
    let start = Instant::now();
    let open = |c: usize| {
        let cam = SimCamera::new(
            c,
            renderer.clone(),
            &cfg.arm,
            cfg.sim.fps,
            joints.clone(),
            start,
        );
        CaptureThread::spawn(&format!("cam{c}"), queue, move || Ok(cam))
    };
    Ok([open(0)?, open(1)?])
}

/// What a daemon runs against.
pub struct Rig {
    pub mode: Mode,
    pub arm: BoxedArm,
    pub cameras: [Box<dyn FrameSource + Send>; 2],
    pub fps: f64,
    /// The simulated controller, in sim mode (stops when dropped).
    pub sim: Option<SimController>,
}

impl Rig {
    /// The simulated controller and cameras.
    pub fn sim(cfg: &Config) -> anyhow::Result<Self> {
        let (controller, arm) = sim_arm(cfg)?;
        let [c0, c1] = sim_cameras(cfg, &controller.handle(), CAMERA_QUEUE)?;
        Ok(Self {
            mode: Mode::Sim,
            arm: Box::new(arm),
            cameras: [Box::new(c0), Box::new(c1)],
            fps: cfg.sim.fps,
            sim: Some(controller),
        })
    }

    /// The configured serial port and cameras.
    pub fn live(cfg: &Config) -> anyhow::Result<Self> {
        let line = arm_setup::line_settings(cfg, &cfg.serial.port);
        let transport = SerialTransport::open(&line)?;
        let mut arm = CrsArm::new(
            transport,
            arm_setup::arm_model(cfg)?,
            arm_setup::driver_settings(cfg),
        );
        let info = arm
            .connect()
            .with_context(|| format!("connecting to the controller on {}", cfg.serial.port))?;
        if info.state != State::Idle {
            anyhow::bail!(
                "the controller on {} is {:?}: home the arm first (`visroad arm home`)",
                cfg.serial.port,
                info.state
            );
        }
        let [c0, c1] = open_cameras(cfg)?;
        Ok(Self {
            mode: Mode::Live,
            arm: Box::new(arm),
            cameras: [Box::new(c0), Box::new(c1)],
            fps: cfg.capture.fps,
            sim: None,
        })
    }

    /// The simulated controller's handle (sim mode).
    pub fn sim_handle(&self) -> Option<SimHandle> {
        self.sim.as_ref().map(SimController::handle)
    }
}
