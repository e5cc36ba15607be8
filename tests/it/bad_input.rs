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
        err.contains("--timeout-s") && err.contains("0.1..=86400 seconds"),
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
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["cameras", "list"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before anything is written, as `| head` does.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    no_panic(&String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.signal(), Some(libc::SIGPIPE), "{:?}", o.status);
}
