//! Every `FrameSource` in the program through the one contract
//! (`visroad_camera::contract`): the simulator's cameras, the capture
//! thread around them, and recording playback, including a recording cut
//! short. V4L2 capture runs through the same check in the camera crate's
//! hardware tests.

use std::sync::Arc;
use std::time::Instant;

use visroad::config::Config;
use visroad::record::{Playback, RecordingInfo, RecordingWriter};
use visroad::rig::cameras::sim_cameras;
use visroad::sim::Renderer;
use visroad::sim::camera::{JointsNow, SimCamera};
use visroad_camera::contract::{Promise, Seen, check};
use visroad_camera::{FrameSource, PixelFormat};

fn config() -> Config {
    Config::embedded().unwrap()
}

fn still() -> JointsNow {
    Arc::new(|| vec![10.0, 20.0, -30.0, 0.0, 0.0, 0.0])
}

fn promise(cfg: &Config, frames: usize) -> Promise {
    Promise {
        width: cfg.cameras[0].width,
        height: cfg.cameras[0].height,
        // The simulator renders colour, whatever the scene.
        format: PixelFormat::Rgb8,
        frames,
    }
}

#[test]
fn the_simulated_camera_keeps_the_contract() {
    let cfg = config();
    // A fast frame rate: the camera paces itself to it.
    let renderer = Arc::new(Renderer::new(&cfg));
    for cam in 0..2 {
        let mut c = SimCamera::new(
            cam,
            renderer.clone(),
            &cfg.arm,
            1000.0,
            still(),
            Instant::now(),
        );
        let seen = check(&mut c, &promise(&cfg, 12)).unwrap();
        assert_eq!(
            seen,
            Seen {
                frames: 12,
                ended: false
            }
        );
    }
}

#[test]
fn the_capture_thread_keeps_the_contract() {
    let mut cfg = config();
    cfg.sim.fps = 200.0;
    let [mut a, mut b] = sim_cameras(&cfg, still(), 4).unwrap();
    for c in [&mut a as &mut dyn FrameSource, &mut b] {
        assert_eq!(check(c, &promise(&cfg, 8)).unwrap().frames, 8);
    }
}

#[test]
fn playback_keeps_the_contract_and_ends_for_good() {
    let cfg = config();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.mcap");
    let info = RecordingInfo::new("", "test", 30.0, ["a".into(), "b".into()]);
    let mut w = RecordingWriter::create(&path, &cfg.record, &info, false).unwrap();
    let renderer = Arc::new(Renderer::new(&cfg));
    let mut cams = [0, 1].map(|c| {
        SimCamera::new(
            c,
            renderer.clone(),
            &cfg.arm,
            1000.0,
            still(),
            Instant::now(),
        )
    });
    for _ in 0..5 {
        for (c, cam) in cams.iter_mut().enumerate() {
            w.write_frame(c, &cam.next_frame().unwrap().unwrap())
                .unwrap();
        }
    }
    w.finish().unwrap();
    for cam in 0..2 {
        let mut p = Playback::open(&path, cam, None, false).unwrap();
        let seen = check(&mut p, &promise(&cfg, 100)).unwrap();
        assert_eq!(
            seen,
            Seen {
                frames: 5,
                ended: true
            },
            "cam{cam}"
        );
    }
}
