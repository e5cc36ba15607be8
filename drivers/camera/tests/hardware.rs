//! Tests against a real V4L2 camera: `cargo test -p visroad-camera
//! --features hardware-tests`. The device is `$VISROAD_TEST_CAMERA`
//! (default `/dev/video0`); a second camera for pairing is
//! `$VISROAD_TEST_CAMERA1` (skipped when unset).
#![cfg(feature = "hardware-tests")]

use std::path::PathBuf;
use std::time::Duration;

use visroad_camera::pairing::{PairedSources, default_tolerance_ns};
use visroad_camera::v4l2::{CaptureSpec, V4l2Camera, list_devices};
use visroad_camera::{CaptureThread, FrameSource, PixelFormat};

fn device(var: &str, default: Option<&str>) -> Option<PathBuf> {
    std::env::var(var)
        .ok()
        .or(default.map(String::from))
        .map(PathBuf::from)
}

fn spec(format: PixelFormat) -> CaptureSpec {
    CaptureSpec {
        width: 640,
        height: 480,
        format,
        fps: 30.0,
        buffers: 4,
        timeout: Duration::from_millis(2000),
        reopen_attempts: 2,
    }
}

#[test]
fn the_camera_is_listed_with_formats() {
    let path = device("VISROAD_TEST_CAMERA", Some("/dev/video0")).unwrap();
    let canonical = std::fs::canonicalize(&path).unwrap();
    let found = list_devices();
    let info = found
        .iter()
        .find(|d| std::fs::canonicalize(&d.path).unwrap() == canonical)
        .expect("camera listed");
    assert!(info.capture, "{info:?}");
    assert!(!info.formats.is_empty(), "{info:?}");
}

#[test]
fn yuyv_frames_are_monotonic_and_sized() {
    let path = device("VISROAD_TEST_CAMERA", Some("/dev/video0")).unwrap();
    let mut cam = V4l2Camera::open(&path, &spec(PixelFormat::Yuyv)).unwrap();
    let mut last = None;
    for _ in 0..60 {
        let f = cam.next_frame().unwrap().unwrap();
        f.validate().unwrap();
        assert_eq!((f.width, f.height, f.format), (640, 480, PixelFormat::Yuyv));
        if let Some((seq, t)) = last {
            assert!(f.t_ns > t && f.seq > seq);
        }
        last = Some((f.seq, f.t_ns));
    }
    assert_eq!(cam.stats().frames, 60);
}

#[test]
fn the_camera_keeps_the_frame_source_contract() {
    use visroad_camera::contract::{Promise, check};
    let path = device("VISROAD_TEST_CAMERA", Some("/dev/video0")).unwrap();
    let mut cam = V4l2Camera::open(&path, &spec(PixelFormat::Yuyv)).unwrap();
    let promise = Promise {
        width: 640,
        height: 480,
        format: PixelFormat::Yuyv,
        frames: 30,
    };
    let seen = check(&mut cam, &promise).unwrap();
    assert_eq!((seen.frames, seen.ended), (30, false));
}

#[test]
fn mjpeg_frames_are_jpegs() {
    let path = device("VISROAD_TEST_CAMERA", Some("/dev/video0")).unwrap();
    let Ok(mut cam) = V4l2Camera::open(&path, &spec(PixelFormat::Mjpeg)) else {
        eprintln!("camera offers no MJPEG 640x480; skipped");
        return;
    };
    for _ in 0..10 {
        let f = cam.next_frame().unwrap().unwrap();
        assert_eq!(f.data[..2], [0xFF, 0xD8], "starts with SOI");
        assert_eq!(
            (f.width, f.height, f.format),
            (640, 480, PixelFormat::Mjpeg)
        );
    }
}

#[test]
fn a_second_open_of_a_streaming_camera_is_busy() {
    let path = device("VISROAD_TEST_CAMERA", Some("/dev/video0")).unwrap();
    let _first = V4l2Camera::open(&path, &spec(PixelFormat::Yuyv)).unwrap();
    let e = V4l2Camera::open(&path, &spec(PixelFormat::Yuyv))
        .err()
        .unwrap();
    assert!(e.to_string().contains("busy"), "{e}");
}

#[test]
fn two_cameras_on_threads_pair() {
    let (Some(p0), Some(p1)) = (
        device("VISROAD_TEST_CAMERA", Some("/dev/video0")),
        device("VISROAD_TEST_CAMERA1", None),
    ) else {
        eprintln!("VISROAD_TEST_CAMERA1 unset; skipped");
        return;
    };
    let s = spec(PixelFormat::Mjpeg);
    let s1 = s.clone();
    let mut c0 = CaptureThread::spawn("cam0", 8, move || V4l2Camera::open(&p0, &s)).unwrap();
    let mut c1 = CaptureThread::spawn("cam1", 8, move || V4l2Camera::open(&p1, &s1)).unwrap();
    let mut paired = PairedSources::new(&mut c0, &mut c1, default_tolerance_ns(30.0));
    for _ in 0..90 {
        let p = paired.next_pair().unwrap().unwrap();
        assert!(p.skew_ns().unsigned_abs() < default_tolerance_ns(30.0));
    }
    eprintln!("{}", paired.stats());
}
