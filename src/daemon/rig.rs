//! The hardware side of a run: the arm driver and the two cameras, either
//! the real ones (the configured serial port and V4L2 devices) or the
//! simulated ones (the simulated controller on a pseudo-terminal, paced at
//! the baud rate, and the simulator's cameras rendering its true joint
//! state), so the same daemon closes the loop on any machine.

use std::sync::Arc;

use anyhow::Context as _;
use visroad_camera::FrameSource;
use visroad_crs::sim::{SimController, SimHandle};
use visroad_crs::transport::Transport;
use visroad_crs::{Arm, CrsArm, SerialTransport, State};
use visroad_ipc::Mode;

use super::recorder::{Recorder, Tap};
use crate::cli::arm_setup;
use crate::config::Config;
use crate::record::live::{open_cameras, sim_cameras};
use crate::sim::camera::JointsNow;

/// Frames a camera thread holds for the estimator: few, so a slow
/// estimator drops frames instead of working on old ones.
const CAMERA_QUEUE: usize = 1;

/// A driver connected to a controller.
pub type BoxedArm = Box<dyn Arm + Send>;

/// The simulated controller started homed and powered on, with a driver
/// connected to it over the pty.
pub fn sim_arm(cfg: &Config) -> anyhow::Result<(SimController, CrsArm<SerialTransport>)> {
    let (mut arm, controller) = arm_setup::sim_arm(cfg)?;
    arm.connect()
        .context("connecting to the simulated controller")?;
    Ok((controller, arm))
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
    /// The simulated controller and cameras; with `recorder`, the serial
    /// traffic is recorded.
    pub fn sim(cfg: &Config, recorder: Option<Recorder>) -> anyhow::Result<Self> {
        let (arm, controller): (BoxedArm, SimController) = match recorder {
            None => {
                let (controller, arm) = sim_arm(cfg)?;
                (Box::new(arm), controller)
            }
            Some(r) => {
                let (mut arm, controller) = arm_setup::sim_arm_with(cfg, |t| Tap::new(t, r))?;
                arm.connect()
                    .context("connecting to the simulated controller")?;
                (Box::new(arm), controller)
            }
        };
        let handle = controller.handle();
        let joints: JointsNow = Arc::new(move || handle.joints_deg());
        let [c0, c1] = sim_cameras(cfg, joints, CAMERA_QUEUE)?;
        Ok(Self {
            mode: Mode::Sim,
            arm,
            cameras: [Box::new(c0), Box::new(c1)],
            fps: cfg.sim.fps,
            sim: Some(controller),
        })
    }

    /// The configured serial port and cameras; with `recorder`, the serial
    /// traffic is recorded.
    pub fn live(cfg: &Config, recorder: Option<Recorder>) -> anyhow::Result<Self> {
        let arm: BoxedArm = match recorder {
            None => Box::new(connect_live(cfg, arm_setup::open_arm(cfg)?)?),
            Some(r) => Box::new(connect_live(
                cfg,
                arm_setup::open_arm_with(cfg, |t| Tap::new(t, r))?,
            )?),
        };
        let [c0, c1] = open_cameras(cfg)?;
        Ok(Self {
            mode: Mode::Live,
            arm,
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

/// Connects to a real controller, which must be homed and powered.
fn connect_live<T: Transport>(cfg: &Config, mut arm: CrsArm<T>) -> anyhow::Result<CrsArm<T>> {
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
    Ok(arm)
}
