//! `visroad arm --port <pty> ...` against `visroad sim controller`, as a
//! person would run them: the simulator prints its pty path first, the
//! arm commands home the arm and stream a waypoint file.

use crate::common::fails;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_visroad");

/// Kills the simulator however the test ends.
struct Sim(Child);

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The embedded configuration at a fast baud rate, so the test is quick.
fn fast_config(dir: &std::path::Path) -> std::path::PathBuf {
    let text = visroad::config::DEFAULT_TOML
        .replacen("baud = 38400", "baud = 230400", 1)
        .replacen("min_poll_ms = 100", "min_poll_ms = 20", 1);
    let path = dir.join("fast.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `visroad --config CONFIG -q ARGS...`
fn visroad(config: &std::path::Path, args: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args(["--config", config.to_str().unwrap(), "-q"])
        .args(args);
    c
}

fn arm(config: &std::path::Path, port: &str, args: &[&str]) -> std::process::Output {
    let out = visroad(config, &["arm", "--port", port])
        .args(args)
        .output()
        .unwrap();
    eprintln!(
        "arm {args:?}: {}\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn stream_a_waypoint_file_against_the_simulated_controller() {
    let dir = tempfile::tempdir().unwrap();
    let config = fast_config(dir.path());
    let mut child = visroad(&config, &["sim", "controller"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let _sim = Sim(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let port = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("the simulator printed no pty path")
        .trim()
        .to_string();
    assert!(port.starts_with("/dev/pts/"), "{port:?}");

    // A fresh controller is not homed: motion is refused (exit 1), homing works.
    let out = arm(&config, &port, &["move", "--joints", "5,5,-5"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not homed"));
    assert!(arm(&config, &port, &["home"]).status.success());

    let csv = dir.path().join("w.csv");
    let mut text = String::from("j0_deg,j1_deg,j2_deg\n");
    for i in 0..8 {
        text.push_str(&format!("{},{},{}\n", 2 * i, i, -i));
    }
    std::fs::write(&csv, text).unwrap();
    let t0 = Instant::now();
    let out = arm(
        &config,
        &port,
        &["stream", "--waypoints", csv.to_str().unwrap()],
    );
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("reached 8 waypoints"), "{stdout}");
    assert!(t0.elapsed() < Duration::from_secs(30));

    // The arm is where the last row put it (learned joints), the rest at their fixed angles.
    let out = arm(&config, &port, &["where"]);
    let text = String::from_utf8_lossy(&out.stdout);
    let angle = |name: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap();
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    assert!((angle("waist") - 14.0).abs() < 0.1, "{text}");
    assert!((angle("shoulder") - 7.0).abs() < 0.1, "{text}");
    assert!((angle("elbow") + 7.0).abs() < 0.1, "{text}");
    assert!((angle("wrist_pitch") - 30.0).abs() < 0.1, "{text}");

    // Outside the limits: refused before sending, exit 2.
    let out = arm(&config, &port, &["move", "--joints", "0,95,0"]);
    fails(&out);
    // A malformed file: exit 2, naming the line.
    std::fs::write(&csv, "j0_deg,j1_deg,j2_deg\n1,2\n").unwrap();
    let out = arm(
        &config,
        &port,
        &["stream", "--waypoints", csv.to_str().unwrap()],
    );
    assert!(fails(&out).contains("w.csv:2"));
}

#[test]
fn dry_run_needs_no_port() {
    let dir = tempfile::tempdir().unwrap();
    let config = fast_config(dir.path());
    let out = visroad(&config, &["arm", "--dry-run"])
        .args(["move", "--joints", "10,-10,20", "--speed", "50"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("reached:"), "{stdout}");
}
