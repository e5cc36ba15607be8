//! The bad inputs of issue 23 through the binary: seconds, angles and steps
//! that used to pass validation and then panic or exhaust memory, broken
//! pipes, missing files and crafted model files. Each ends in exit 2 with a
//! message naming the input (or, for the pipe, quietly), never in a panic.

use std::path::{Path, PathBuf};

use crate::common::{fails, visroad};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The embedded configuration with `replace` replaced by `by`, written to `dir/c.toml`.
fn config_with(dir: &Path, replace: &str, by: &str) -> PathBuf {
    let text = visroad::config::DEFAULT_TOML;
    assert!(text.contains(replace), "{replace:?} not in the default");
    let path = dir.join("c.toml");
    std::fs::write(&path, text.replacen(replace, by, 1)).unwrap();
    path
}

#[track_caller]
fn no_panic(err: &str) {
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn seconds_keys_that_no_duration_can_hold_are_refused_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    for (replace, by, key) in [
        (
            "home_timeout_s = 60.0",
            "home_timeout_s = 1e300",
            "crs.home_timeout_s",
        ),
        (
            "deadline_slack_s = 2.0",
            "deadline_slack_s = nan",
            "crs.deadline_slack_s",
        ),
        (
            "deadline_cap_s = 120.0",
            "deadline_cap_s = 1e300",
            "crs.deadline_cap_s",
        ),
        (
            "divergence_s = 0.5",
            "divergence_s = 1e300",
            "daemon.divergence_s",
        ),
        (
            "position_poll_s = 0.35",
            "position_poll_s = 1e300",
            "daemon.position_poll_s",
        ),
        (
            "fps = 30.0\nnoise_sigma",
            "fps = 1e-300\nnoise_sigma",
            "sim.fps",
        ),
    ] {
        let cfg = config_with(tmp.path(), replace, by);
        let err = fails(&visroad(&["--config", s(&cfg), "halt"]));
        no_panic(&err);
        assert!(
            err.contains(&format!("key `{key}`")) && err.contains("must be within"),
            "{by}: {err}"
        );
    }
}

#[test]
fn seconds_flags_are_refused_before_anything_is_sent() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("r.mcap");
    let err = fails(&visroad(&[
        "record",
        "--sim",
        "--out",
        s(&rec),
        "--duration",
        "1e300",
    ]));
    assert!(
        err.contains("--duration") && err.contains("0.001..=2592000 seconds"),
        "{err}"
    );
    assert!(!rec.exists());
    let err = fails(&visroad(&["halt", "--timeout-s", "nan"]));
    assert!(
        err.contains("--timeout-s") && err.contains("got NaN"),
        "{err}"
    );
    // No daemon serves this prefix: had the goal been sent first, the
    // client would have reported that instead (and exited 1).
    let cfg = config_with(
        tmp.path(),
        "ipc_prefix = \"visroad_\"",
        &format!("ipc_prefix = \"vrbad_{}_\"", std::process::id()),
    );
    let err = fails(&visroad(&[
        "--config",
        s(&cfg),
        "goal",
        "--joints",
        "1,2,3",
        "--timeout-s",
        "nan",
    ]));
    assert!(
        err.contains("--timeout-s") && err.contains("1..=86400 seconds"),
        "{err}"
    );
    assert!(!err.contains("no visroad daemon"), "{err}");
}

#[test]
fn a_step_that_would_explode_a_path_into_billions_of_waypoints_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config_with(tmp.path(), "max_step_deg = 5.0", "max_step_deg = 1e-9");
    let err = fails(&visroad(&[
        "--config",
        s(&cfg),
        "plan",
        "--model",
        "m.vrm",
        "--from-joints",
        "0,0,0",
        "--to-joints",
        "10,10,10",
    ]));
    assert!(
        err.contains("key `plan.max_step_deg`") && err.contains("0.1..=180 degrees"),
        "{err}"
    );
}

#[test]
fn train_on_a_label_of_1e200_degrees_names_the_file_and_row() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    crate::common::ok(&visroad(&[
        "-q",
        "dataset",
        "synth",
        "--out",
        s(&ds),
        "--n",
        "4",
    ]));
    let csv = ds.join("joints.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let fields: Vec<&str> = lines[2].split(',').collect();
    lines[2] = format!("{},1e200,{}", fields[0], fields[2..].join(","));
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let out = tmp.path().join("m.vrm");
    let err = fails(&visroad(&[
        "-q",
        "train",
        "--dataset",
        s(&ds),
        "--out",
        s(&out),
    ]));
    no_panic(&err);
    assert!(
        err.contains(&format!("{}:3", csv.display()))
            && err.contains("j0_deg `1e200` lies outside"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn output_into_a_closed_pipe_ends_quietly_instead_of_panicking() {
    use std::os::unix::process::ExitStatusExt;
    // The reader is gone before the child starts, as after `| head` exits:
    // closing it after the spawn would race the child's first write.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["cameras", "list"])
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    no_panic(&String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.signal(), Some(libc::SIGPIPE), "{:?}", o.status);
}

#[test]
fn a_missing_input_file_exits_2_naming_it_and_printing_the_os_error_once() {
    let tmp = tempfile::tempdir().unwrap();
    let (cam0, cam1) = (tmp.path().join("none0.png"), tmp.path().join("none1.png"));
    let model = tmp.path().join("none.vrm");
    let config = tmp.path().join("none.toml");
    for args in [
        vec!["goal", "--images", s(&cam0), s(&cam1)],
        vec![
            "estimate",
            "--model",
            s(&model),
            "--images",
            s(&cam0),
            s(&cam1),
        ],
        vec!["--config", s(&config), "halt"],
    ] {
        let err = fails(&visroad(&args));
        no_panic(&err);
        assert!(
            err.contains(tmp.path().to_str().unwrap()),
            "{args:?}: {err}"
        );
        assert_eq!(
            err.matches("No such file or directory").count(),
            1,
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_fifo_named_as_a_goal_image_is_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("goal.png");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only creates a file.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["goal", "--images", s(&fifo), s(&fifo)])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > std::time::Duration::from_secs(20) {
            let _ = child.kill();
            panic!("visroad goal still blocked on the FIFO after 20 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let err = fails(&child.wait_with_output().unwrap());
    assert!(
        err.contains(s(&fifo)) && err.contains("not a regular file (a FIFO)"),
        "{err}"
    );
}

#[test]
fn arm_refuses_an_out_of_limit_target_before_opening_the_port() {
    let tmp = tempfile::tempdir().unwrap();
    // A port that does not exist: had the driver been reached, the error
    // would be about the port, and on a real one SPEED would have been sent.
    let port = tmp.path().join("ttyNONE");
    let err = fails(&visroad(&[
        "arm",
        "--port",
        s(&port),
        "move",
        "--joints",
        "0,95,0",
    ]));
    assert!(
        err.contains("--joints: shoulder at 95 deg is outside its limits -90 to 90 deg"),
        "{err}"
    );
    assert!(!err.contains("ttyNONE"), "{err}");
    let err = fails(&visroad(&[
        "arm",
        "--port",
        s(&port),
        "move",
        "--joints",
        "0,10,0",
        "--speed",
        "90",
    ]));
    assert!(
        err.contains("--speed 90: expected a percent, 1 to 50"),
        "{err}"
    );
    let csv = tmp.path().join("w.csv");
    std::fs::write(&csv, "j0_deg,j1_deg,j2_deg\n0,0,0\n500,0,0\n").unwrap();
    let err = fails(&visroad(&[
        "arm",
        "--port",
        s(&port),
        "stream",
        "--waypoints",
        s(&csv),
    ]));
    assert!(
        err.contains("w.csv row 3: waist at 500 deg is outside its limits"),
        "{err}"
    );
}

#[test]
fn a_rejected_goal_prints_the_daemons_reason_not_just_its_code() {
    use crate::common::sim_daemon::{SimDaemon, config_file};
    let d = SimDaemon::start("reason", &[]);
    let (_dir, cfg) = config_file(&d.text);
    let err = fails(&visroad(&[
        "--config",
        s(&cfg),
        "goal",
        "--joints",
        "0,0,500",
    ]));
    assert!(
        err.contains(
            "goal rejected: OutOfLimits: goal [0.0, 0.0, 500.0]° is outside the joint limits"
        ),
        "{err}"
    );
}

#[test]
fn record_stopped_by_sigterm_finishes_its_file_as_on_ctrl_c() {
    use visroad::record::{Entry, RecordingReader};
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("r.mcap");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["-q", "record", "--sim", "--out", s(&rec)])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough for frames to be written whatever the machine's load.
    std::thread::sleep(std::time::Duration::from_secs(3));
    // SAFETY: signalling the child this test started.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{:?}: {err}", o.status);
    // An unfinished file ends in an error here; a finished one in `None`.
    let mut reader = RecordingReader::open(&rec).unwrap();
    let mut frames = 0;
    while let Some(e) = reader.next_entry().unwrap() {
        frames += usize::from(matches!(e, Entry::Frame { .. }));
    }
    assert!(frames > 0, "no frame in {err}");
}

#[test]
fn a_second_daemon_on_the_same_ipc_prefix_exits_before_it_opens_any_device() {
    use crate::common::sim_daemon::{SimDaemon, config_file, model};
    let d = SimDaemon::start("second", &[]);
    let (dir, cfg) = config_file(&d.text);
    // Hardware that does not exist: had the devices been opened first,
    // the error would name the port.
    let port = dir.path().join("ttyNONE");
    let o = visroad(&[
        "--config",
        s(&cfg),
        "daemon",
        "--model",
        s(&model().1),
        "--port",
        s(&port),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    no_panic(&err);
    assert!(
        err.contains("another visroad daemon already serves this IPC domain"),
        "{err}"
    );
    assert!(!err.contains("ttyNONE"), "{err}");
    // The first daemon still serves.
    assert!(
        d.client
            .halt(1, std::time::Duration::from_secs(5))
            .unwrap()
            .is_some()
    );
}
