//! The hardware side of a run, opened in one place for the daemon,
//! `record`, `collect` and `arm`: the arm driver and the two cameras,
//! either the real ones (the configured serial port and V4L2 devices) or
//! the simulated ones (the simulated controller on a pseudo-terminal, paced
//! at the baud rate, and the simulator's cameras rendering its true joint
//! state), so the same program closes the loop on any machine.
//!
//! - [`crs`]: the CRS driver's settings from the configuration;
//! - [`cameras`]: the two capture threads, V4L2 or simulated.

pub mod cameras;
pub mod crs;

use std::sync::Arc;

use anyhow::Context as _;
use visroad_camera::{CaptureThread, FrameError, FrameSource};
use visroad_crs::sim::{SimController, SimHandle};
use visroad_crs::transport::Transport;
use visroad_crs::{Arm, ControllerInfo, CrsArm, SerialTransport, State, Tap, TapSink};
use visroad_ipc::Mode;

use crate::config::Config;
use crate::error::BadInput;
use crate::sim::camera::JointsNow;

/// Frames a camera thread holds for the daemon's estimator: few, so a slow
/// estimator drops frames instead of working on old ones.
const CAMERA_QUEUE: usize = 1;

/// A driver connected to a controller.
pub type BoxedArm = Box<dyn Arm + Send>;

/// The driver, not yet connected, on the controller at `serial.port`, or
/// (`sim`) on an in-process simulated controller, homed and powered, that
/// runs as long as the returned [`SimController`] lives.
pub fn open_arm(
    cfg: &Config,
    sim: bool,
) -> anyhow::Result<(CrsArm<SerialTransport>, Option<SimController>)> {
    if sim {
        let (arm, controller) = crs::sim_arm(cfg)?;
        Ok((arm, Some(controller)))
    } else {
        Ok((crs::open_arm(cfg)?, None))
    }
}

/// Refuses a controller that cannot move yet: motion needs a homed,
/// powered arm (`at` names the port for the message).
pub fn require_idle(info: &ControllerInfo, at: &str) -> Result<(), BadInput> {
    if info.state == State::Idle {
        Ok(())
    } else {
        Err(BadInput(format!(
            "the controller on {at} is {:?}: home the arm first (`visroad arm home`)",
            info.state
        )))
    }
}

/// The two cameras, each on its capture thread holding at most `queue`
/// frames: the configured V4L2 devices, or (with a simulated controller)
/// the simulator's views of its arm. Also says which (`v4l2` or `sim`, for
/// recordings) and at what frame rate.
pub fn cameras(
    cfg: &Config,
    sim: Option<&SimController>,
    queue: usize,
) -> Result<([CaptureThread; 2], &'static str, f64), FrameError> {
    match sim {
        Some(controller) => {
            let handle = controller.handle();
            let joints: JointsNow = Arc::new(move || handle.joints_deg());
            Ok((
                cameras::sim_cameras(cfg, joints, queue)?,
                "sim",
                cfg.sim.fps,
            ))
        }
        None => Ok((cameras::open_cameras(cfg, queue)?, "v4l2", cfg.capture.fps)),
    }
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
    /// The simulated controller and cameras, connected; with `tap`, the
    /// serial traffic is shown to it.
    pub fn sim(cfg: &Config, tap: Option<Box<dyn TapSink>>) -> anyhow::Result<Self> {
        let at = "the simulated controller";
        let (arm, controller) = match tap {
            None => {
                let (arm, controller) = crs::sim_arm(cfg)?;
                (ready(arm, at)?, controller)
            }
            Some(sink) => {
                let (arm, controller) = crs::sim_arm_with(cfg, |t| Tap::new(t, sink))?;
                (ready(arm, at)?, controller)
            }
        };
        let ([c0, c1], _, fps) = cameras(cfg, Some(&controller), CAMERA_QUEUE)?;
        Ok(Self {
            mode: Mode::Sim,
            arm,
            cameras: [Box::new(c0), Box::new(c1)],
            fps,
            sim: Some(controller),
        })
    }

    /// The configured serial port and cameras, connected to a homed
    /// controller; with `tap`, the serial traffic is shown to it.
    pub fn live(cfg: &Config, tap: Option<Box<dyn TapSink>>) -> anyhow::Result<Self> {
        let at = &cfg.serial.port;
        let arm = match tap {
            None => ready(crs::open_arm(cfg)?, at)?,
            Some(sink) => ready(crs::open_arm_with(cfg, |t| Tap::new(t, sink))?, at)?,
        };
        let ([c0, c1], _, fps) = cameras(cfg, None, CAMERA_QUEUE)?;
        Ok(Self {
            mode: Mode::Live,
            arm,
            cameras: [Box::new(c0), Box::new(c1)],
            fps,
            sim: None,
        })
    }

    /// The simulated controller's handle (sim mode).
    pub fn sim_handle(&self) -> Option<SimHandle> {
        self.sim.as_ref().map(SimController::handle)
    }
}

/// `arm` connected to a controller ready to move; `at` names it in errors.
fn ready<T: Transport + 'static>(mut arm: CrsArm<T>, at: &str) -> anyhow::Result<BoxedArm> {
    let info = arm
        .connect()
        .with_context(|| format!("connecting to {at}"))?;
    require_idle(&info, at)?;
    Ok(Box::new(arm))
}
