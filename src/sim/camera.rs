//! The simulator as a camera: a [`FrameSource`] that renders one view of
//! the arm at whatever joint state a function reports now (the simulated
//! controller's), paced at `sim.fps` and stamped on `CLOCK_MONOTONIC` like
//! a V4L2 frame (RGB8, as a colour camera), so recording, pairing and
//! labelling run on it unchanged; `sim.disturb` shifts or covers it for
//! its configured windows.

use std::sync::Arc;
use std::time::{Duration, Instant};

use visroad_camera::clock::monotonic_ns;
use visroad_camera::{Frame, FrameError, FrameSource, PixelFormat};

use super::{Renderer, Scratch};
use crate::config::ArmConfig;
use crate::kinematics::forward;

/// How long before a frame's exposure its arm-independent part is rendered
/// (that part takes about 1 ms here; the lead leaves room for a busy core).
const PREPARE_LEAD: Duration = Duration::from_millis(4);

fn sleep_until(t: Instant) {
    if let Some(wait) = t.checked_duration_since(Instant::now()) {
        std::thread::sleep(wait);
    }
}

/// Every axis's angle now, in degrees.
pub type JointsNow = Arc<dyn Fn() -> Vec<f64> + Send + Sync>;

/// Camera `cam` of the simulated scene.
pub struct SimCamera {
    cam: usize,
    name: String,
    renderer: Arc<Renderer>,
    arm: ArmConfig,
    joints: JointsNow,
    start: Instant,
    period: Duration,
    seq: u64,
    scratch: Scratch,
}

impl SimCamera {
    /// Frames start at `start` and follow every `1/fps`; give both cameras
    /// the same `start` and they expose together, as triggered cameras would.
    pub fn new(
        cam: usize,
        renderer: Arc<Renderer>,
        arm: &ArmConfig,
        fps: f64,
        joints: JointsNow,
        start: Instant,
    ) -> Self {
        Self {
            cam,
            name: format!("sim cam{cam}"),
            renderer,
            arm: arm.clone(),
            joints,
            start,
            period: crate::config::seconds::from_validated(1.0 / fps),
            seq: 0,
            scratch: Scratch::default(),
        }
    }
}

impl FrameSource for SimCamera {
    fn name(&self) -> &str {
        &self.name
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
        // What does not depend on the arm (noise, cleared buffers) is done
        // before the exposure instant, as a sensor's pipeline would be
        // ready for it; only the arm's part lies between stamp and frame.
        // Exposures start one lead after `start`, so the first has its lead too.
        let lead = (self.period / 4).min(PREPARE_LEAD);
        let due = self.start + lead + self.period.mul_f64(self.seq as f64);
        sleep_until(due - lead);
        let p0 = monotonic_ns();
        self.renderer
            .prepare_view(self.cam, self.seq, &mut self.scratch);
        let prepare_us = (monotonic_ns() - p0) / 1000;
        sleep_until(due);
        // The exposure instant: the joint state and the timestamp go together.
        let t_ns = monotonic_ns();
        let q = (self.joints)();
        let caps = forward(&self.arm, &q).capsules(&self.arm.radii_m);
        let cam = self.renderer.camera(self.cam);
        let mut data =
            self.renderer
                .render_view(self.cam, Some(&caps), self.seq, &mut self.scratch);
        // Disturbances keep the wall clock: a camera that renders slower
        // than `fps` is still knocked when the configuration says.
        let since_start = self.start.elapsed().as_secs_f64();
        self.renderer
            .disturb(self.cam, since_start, self.seq, &mut data);
        tracing::trace!(
            camera = self.cam,
            render_us = (monotonic_ns() - t_ns) / 1000,
            prepare_us,
            "frame rendered"
        );
        let frame = Frame {
            seq: self.seq,
            t_ns,
            format: PixelFormat::Rgb8,
            width: cam.width,
            height: cam.height,
            data,
        };
        self.seq += 1;
        Ok(Some(frame))
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;
    use crate::config::Config;

    #[test]
    fn renders_the_state_reported_now_at_the_frame_rate() {
        let cfg = Config::embedded().unwrap();
        let renderer = Arc::new(Renderer::new(&cfg));
        let state = Arc::new(Mutex::new(cfg.arm.full_joints(&[10.0, 20.0, -30.0])));
        let s = state.clone();
        let joints: JointsNow = Arc::new(move || s.lock().unwrap().clone());
        let mut cam = SimCamera::new(1, renderer.clone(), &cfg.arm, 100.0, joints, Instant::now());
        let a = cam.next_frame().unwrap().unwrap();
        let expected = renderer.render(&cfg.arm.full_joints(&[10.0, 20.0, -30.0]), 0);
        assert_eq!(a.data, expected.frames[1].pixels());
        *state.lock().unwrap() = cfg.arm.full_joints(&[-40.0, 0.0, 10.0]);
        let b = cam.next_frame().unwrap().unwrap();
        let expected = renderer.render(&cfg.arm.full_joints(&[-40.0, 0.0, 10.0]), 1);
        assert_eq!(b.data, expected.frames[1].pixels());
        assert_eq!((a.seq, b.seq), (0, 1));
        assert!(b.t_ns - a.t_ns >= 9_000_000, "paced at 100 fps");
    }
}
