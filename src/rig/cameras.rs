//! The two cameras, each streaming on its own thread: the configured V4L2
//! devices, opened one after the other (so a failure names the camera, and
//! USB bandwidth is claimed in order), or the simulator's two views.

use std::sync::Arc;
use std::time::Instant;

use visroad_camera::v4l2::V4l2Camera;
use visroad_camera::{CaptureThread, FrameError};

use crate::config::Config;
use crate::sim::Renderer;
use crate::sim::camera::{JointsNow, SimCamera};

/// Frames a recording's capture thread holds for a slow writer (one second
/// at 30 fps).
pub const QUEUE_FRAMES: usize = 30;

/// Opens `cfg.cameras[0..2].device` with the `[capture]` settings, each
/// capture thread holding at most `queue` frames.
pub fn open_cameras(cfg: &Config, queue: usize) -> Result<[CaptureThread; 2], FrameError> {
    let open = |cam: usize| {
        let path = std::path::PathBuf::from(&cfg.cameras[cam].device);
        let spec = cfg.capture.spec(&cfg.cameras[cam]);
        CaptureThread::spawn(&format!("cam{cam}"), queue, move || {
            capture_priority(cam);
            V4l2Camera::open(&path, &spec)
        })
    };
    let cam0 = open(0)?;
    let cam1 = open(1)?;
    Ok([cam0, cam1])
}

/// The simulator's two views at `sim.fps`, exposing together, of the arm at
/// whatever `joints` reports at each exposure; each capture thread holds at
/// most `queue` frames for a slow consumer.
pub fn sim_cameras(
    cfg: &Config,
    joints: JointsNow,
    queue: usize,
) -> Result<[CaptureThread; 2], FrameError> {
    let renderer = Arc::new(Renderer::new(cfg));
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
        CaptureThread::spawn(&format!("cam{c}"), queue, move || {
            capture_priority(c);
            Ok(cam)
        })
    };
    Ok([open(0)?, open(1)?])
}

/// Runs on the capture thread: ahead of ordinary work, so frames (and so
/// the estimates a moving arm is supervised by) keep coming on a busy
/// machine.
fn capture_priority(cam: usize) {
    if let Err(error) = visroad_crs::priority::nice_this_thread() {
        tracing::debug!(cam, error, "capture thread keeps the default priority");
    }
}
