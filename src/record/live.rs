//! The two configured cameras, opened one after the other (so a failure
//! names the camera, and USB bandwidth is claimed in order), each streaming
//! on its own thread.

use visroad_camera::v4l2::V4l2Camera;
use visroad_camera::{CaptureThread, FrameError};

use crate::config::Config;

/// Frames a capture thread holds for a slow consumer (one second at 30 fps).
const QUEUE_FRAMES: usize = 30;

/// Opens `cfg.cameras[0..2].device` with the `[capture]` settings.
pub fn open_cameras(cfg: &Config) -> Result<[CaptureThread; 2], FrameError> {
    let open = |cam: usize| {
        let path = std::path::PathBuf::from(&cfg.cameras[cam].device);
        let spec = cfg.capture.spec(&cfg.cameras[cam]);
        CaptureThread::spawn(&format!("cam{cam}"), QUEUE_FRAMES, move || {
            V4l2Camera::open(&path, &spec)
        })
    };
    let cam0 = open(0)?;
    let cam1 = open(1)?;
    Ok([cam0, cam1])
}
