//! `visroad cameras`, `record` and `dataset export/import` through the
//! binary: device errors name the device and exit 2, and a synthesized
//! dataset survives import → export byte for byte in frames and labels.

use std::path::Path;
use std::process::{Command, Output};

fn visroad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(args)
        .output()
        .expect("run visroad")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn cameras_list_runs_and_names_absent_configured_cameras() {
    let o = visroad(&["cameras", "list"]);
    assert!(o.status.success(), "{}", stderr(&o));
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
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/nonexistent/video9") && stderr(&o).contains("no such device"));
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
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a V4L2 device"), "{}", stderr(&o));
    let o = visroad(&["record", "--out", s(&rec), "--duration", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--duration"));
}

fn synth(dir: &Path, n: &str) {
    let o = visroad(&["-q", "dataset", "synth", "--out", s(dir), "--n", n]);
    assert!(o.status.success(), "{}", stderr(&o));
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
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrote 8 frame pairs"));
    let o = visroad(&["-q", "dataset", "export", s(&rec), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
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
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"));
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
    assert!(o.status.success(), "{}", stderr(&o));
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
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("at byte {cut}")) && stderr(&o).contains("truncated"),
        "{}",
        stderr(&o)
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
    assert!(o.status.success(), "{}", stderr(&o));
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
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cam0"), "{}", stderr(&o));
    let o = visroad(&[
        "dataset",
        "export",
        s(&tmp.path().join("none.mcap")),
        "--out",
        s(&tmp.path().join("o")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("none.mcap"));
}
