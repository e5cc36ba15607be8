//! `visroad cameras`, `record` and `dataset export/import` through the
//! binary: device errors name the device and exit 2, and a synthesized
//! dataset survives import → export byte for byte in frames and labels.

use crate::common::{fails, ok, visroad};

use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn cameras_list_runs_and_names_absent_configured_cameras() {
    let o = visroad(&["cameras", "list"]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    // The embedded config's by-id names are placeholders no machine has.
    assert!(out.contains("cameras[0] (front): /dev/v4l/by-id/"), "{out}");
    assert!(out.contains("is not present"), "{out}");
}

#[test]
fn record_names_a_missing_or_unsuitable_camera_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("r.mcap");
    let o = visroad(&[
        "record",
        "--out",
        s(&rec),
        "--duration",
        "1",
        "--cam0",
        "/nonexistent/video9",
    ]);
    let err = fails(&o);
    assert!(err.contains("/nonexistent/video9") && err.contains("no such device"));
    assert!(!rec.exists());
    // --cam1 overrides the second camera the same way (cam0 given something that is no camera).
    let not_a_camera = tmp.path().join("video0");
    std::fs::write(&not_a_camera, b"").unwrap();
    let o = visroad(&[
        "record",
        "--out",
        s(&rec),
        "--cam0",
        s(&not_a_camera),
        "--cam1",
        "/nonexistent/video8",
    ]);
    let err = fails(&o);
    assert!(err.contains("not a V4L2 device"), "{}", err);
    let o = visroad(&["record", "--out", s(&rec), "--duration", "0"]);
    let err = fails(&o);
    assert!(err.contains("--duration"));
}

fn synth(dir: &Path, n: &str) {
    let o = visroad(&["-q", "dataset", "synth", "--out", s(dir), "--n", n]);
    ok(&o);
}

#[test]
fn import_then_export_reproduces_a_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    let (src, rec, out) = (
        tmp.path().join("src"),
        tmp.path().join("r.mcap"),
        tmp.path().join("out"),
    );
    synth(&src, "8");
    let o = visroad(&["-q", "dataset", "import", s(&src), "--out", s(&rec)]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrote 8 frame pairs"));
    let o = visroad(&["-q", "dataset", "export", s(&rec), "--out", s(&out)]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrote 8 labelled frame pairs"));
    assert_eq!(
        std::fs::read(src.join("joints.csv")).unwrap(),
        std::fs::read(out.join("joints.csv")).unwrap()
    );
    let cfg = visroad::config::Config::embedded().unwrap();
    let (a, b) = (
        visroad::dataset::Dataset::open(&src, &cfg).unwrap(),
        visroad::dataset::Dataset::open(&out, &cfg).unwrap(),
    );
    for k in 0..8 {
        for cam in 0..2 {
            assert_eq!(a.frame(cam, k).unwrap(), b.frame(cam, k).unwrap());
        }
    }
    // Existing outputs are kept unless --force.
    let o = visroad(&["-q", "dataset", "import", s(&src), "--out", s(&rec)]);
    let err = fails(&o);
    assert!(err.contains("--force"));
}

#[test]
fn a_truncated_recording_fails_with_its_offset_unless_salvaged() {
    let tmp = tempfile::tempdir().unwrap();
    let (src, rec) = (tmp.path().join("src"), tmp.path().join("r.mcap"));
    synth(&src, "40");
    let cfg_path = tmp.path().join("small-chunks.toml");
    std::fs::write(
        &cfg_path,
        visroad::config::DEFAULT_TOML.replace("chunk_size_kib = 8192", "chunk_size_kib = 1024"),
    )
    .unwrap();
    let o = visroad(&[
        "-q",
        "--config",
        s(&cfg_path),
        "dataset",
        "import",
        s(&src),
        "--out",
        s(&rec),
    ]);
    ok(&o);
    let bytes = std::fs::read(&rec).unwrap();
    let cut = bytes.len() / 2;
    std::fs::write(&rec, &bytes[..cut]).unwrap();
    let o = visroad(&[
        "-q",
        "dataset",
        "export",
        s(&rec),
        "--out",
        s(&tmp.path().join("o1")),
    ]);
    let err = fails(&o);
    assert!(
        err.contains(&format!("at byte {cut}")) && err.contains("truncated"),
        "{}",
        err
    );
    let o = visroad(&[
        "-q",
        "dataset",
        "export",
        s(&rec),
        "--salvage",
        "--out",
        s(&tmp.path().join("o2")),
    ]);
    ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let pairs: usize = stdout.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(pairs > 5 && pairs < 40, "{stdout}");
    assert!(stdout.contains("damaged"), "{stdout}");
}

#[test]
fn import_of_a_dataset_with_a_missing_frame_exits_2_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    synth(&src, "4");
    std::fs::remove_file(src.join("cam0").join("000001.png")).unwrap();
    let o = visroad(&[
        "dataset",
        "import",
        s(&src),
        "--out",
        s(&tmp.path().join("r.mcap")),
    ]);
    let err = fails(&o);
    assert!(err.contains("cam0"), "{}", err);
    let o = visroad(&[
        "dataset",
        "export",
        s(&tmp.path().join("none.mcap")),
        "--out",
        s(&tmp.path().join("o")),
    ]);
    let err = fails(&o);
    assert!(err.contains("none.mcap"));
}

/// The embedded config at the model's image size, so the test renders little.
fn small_config(dir: &Path) -> (std::path::PathBuf, visroad::config::Config) {
    let text = visroad::config::DEFAULT_TOML
        .replace("width = 640", "width = 220")
        .replace("height = 480", "height = 165");
    let path = dir.join("small.toml");
    std::fs::write(&path, &text).unwrap();
    let cfg =
        visroad::config::Config::from_toml(&text, visroad::config::ConfigSource::Embedded).unwrap();
    (path, cfg)
}

#[test]
fn record_sim_films_the_simulated_arm_with_its_w2_readings() {
    use visroad::record::{Entry, JointTimeline, RecordingReader};

    let tmp = tempfile::tempdir().unwrap();
    let (cfg_path, cfg) = small_config(tmp.path());
    let rec = tmp.path().join("sim.mcap");
    let o = visroad(&[
        "-q",
        "--config",
        s(&cfg_path),
        "record",
        "--sim",
        "--duration",
        "4",
        "--out",
        s(&rec),
    ]);
    ok(&o);
    let mut reader = RecordingReader::open(&rec).unwrap();
    assert_eq!(reader.info().unwrap().source, "sim");
    let (mut frames, mut joints) = ([vec![], vec![]], vec![]);
    while let Some(e) = reader.next_entry().unwrap() {
        match e {
            Entry::Frame { cam, frame } => frames[cam].push(frame),
            Entry::Joints(j) => joints.push(j),
        }
    }
    let mut timeline = JointTimeline::default();
    for j in &joints {
        timeline.push(j.clone()).unwrap();
    }
    // 4 s at sim.fps = 30, less the start; sequence numbers without gaps.
    for f in &frames {
        assert!(f.len() >= 90, "{} frames", f.len());
        assert!(f.iter().enumerate().all(|(i, f)| f.seq == i as u64));
    }
    assert!(timeline.len() >= 20, "{} W2 readings", timeline.len());
    // The simulated arm tours: its readings move by more than a degree.
    let moved = joints.iter().any(|j| {
        j.deg
            .iter()
            .zip(&joints[0].deg)
            .any(|(a, b)| (a - b).abs() > 1.0)
    });
    assert!(moved, "the arm did not move during the recording");
    // A frame taken while the arm holds still is the simulator's render at
    // the W2 reading (to the encoder's resolution: a few edge pixels).
    let renderer = visroad::sim::Renderer::new(&cfg);
    let still_ms = 150_000_000;
    let mut checked = 0;
    for (cam, frames) in frames.iter().enumerate() {
        for f in frames.iter().step_by(5) {
            let (Some(a), Some(q), Some(b)) = (
                timeline.at(f.t_ns.saturating_sub(still_ms), still_ms * 2),
                timeline.at(f.t_ns, still_ms * 2),
                timeline.at(f.t_ns + still_ms, still_ms * 2),
            ) else {
                continue;
            };
            let still = |x: &[f64]| x.iter().zip(&q).all(|(u, v)| (u - v).abs() < 1e-6);
            if !(still(&a) && still(&b)) {
                continue;
            }
            let caps = visroad::kinematics::forward(&cfg.arm, &q).capsules(&cfg.arm.radii_m);
            // Colour frames: three bytes a pixel, one mask byte.
            let n = f.data.len();
            let (mut img, mut mask) = (vec![0; n], vec![0; n / 3]);
            renderer.render_view_into(
                cam,
                Some(&caps),
                f.seq,
                &mut img,
                &mut mask,
                &mut visroad::sim::Scratch::default(),
            );
            let differ = img.iter().zip(&f.data).filter(|(x, y)| x != y).count();
            assert!(
                differ * 200 < n,
                "cam{cam} frame {}: {differ} pixels differ",
                f.seq
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "{checked} still frames checked");
}

#[test]
fn every_command_that_opens_the_controller_takes_port_the_same_way() {
    let tmp = tempfile::tempdir().unwrap();
    let (rec, dir) = (tmp.path().join("r.mcap"), tmp.path().join("c"));
    let port = "/nonexistent/ttyUSB9";
    // `record --joints` reads the configured port: this config names the missing one.
    let cfg = tmp.path().join("port.toml");
    let text = visroad::config::DEFAULT_TOML.replace(
        "port = \"/dev/serial/by-id/usb-FTDI_FT232R_USB_UART-if00-port0\"",
        &format!("port = \"{port}\""),
    );
    assert_ne!(text, visroad::config::DEFAULT_TOML);
    std::fs::write(&cfg, text).unwrap();
    for args in [
        vec!["arm", "where", "--port", port],
        vec![
            "collect",
            "--out",
            s(&dir),
            "--configs",
            "2",
            "--port",
            port,
        ],
        // The port is opened before the cameras: its error comes first.
        vec![
            "record",
            "--out",
            s(&rec),
            "--duration",
            "1",
            "--port",
            port,
        ],
        vec!["--config", s(&cfg), "record", "--out", s(&rec), "--joints"],
    ] {
        let o = visroad(&args);
        let err = fails(&o);
        assert!(
            err.contains(&format!("cannot open serial port {port}")),
            "{args:?}: {}",
            err
        );
    }
    assert!(!rec.exists() && !dir.join("recording.mcap").exists());
    // The simulator replaces every device.
    for cmd in ["record", "collect"] {
        let o = visroad(&[cmd, "--out", s(&rec), "--sim", "--port", "/dev/null"]);
        let err = fails(&o);
        assert!(err.contains("cannot be used with"), "{}", err);
    }
}

#[test]
fn collect_sim_needs_only_the_binary_and_labels_stationary_by_default() {
    let tmp = tempfile::tempdir().unwrap();
    let (cfg_path, cfg) = small_config(tmp.path());
    let out = tmp.path().join("c");
    let o = visroad(&[
        "-q",
        "--config",
        s(&cfg_path),
        "collect",
        "--sim",
        "--configs",
        "2",
        "--hold",
        "0.6",
        "--out",
        s(&out),
    ]);
    ok(&o);
    assert!(out.join("recording.mcap").is_file());
    // Stationary labels carry no uncertainty file; interpolated ones do.
    assert!(!out.join("labels_sigma.csv").exists());
    let ds = visroad::dataset::Dataset::open(&out, &cfg).unwrap();
    assert!(ds.len() >= 10, "{} pairs", ds.len());
    // Held still at two configurations (and the start): at most three distinct labels.
    let mut labels: Vec<Vec<i64>> = (0..ds.len())
        .map(|k| {
            ds.angles(k)
                .iter()
                .map(|a| (a * 10.0).round() as i64)
                .collect()
        })
        .collect();
    labels.dedup();
    assert!(labels.len() <= 3, "{labels:?}");
}
