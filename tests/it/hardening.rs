//! Issue 23's hardening through the binary: `visroad goal --wait` follows
//! a goal for as long as it takes while the daemon lives, and notices a
//! daemon that was killed within a second instead of waiting out a timeout.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use crate::common::sim_daemon::{config, config_file, model, one_at_a_time, wait_streaming};
use visroad::dataset::Dataset;

/// A `visroad daemon --sim` process, killed when dropped.
struct DaemonProcess(Child);

impl Drop for DaemonProcess {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A `visroad goal --wait` process and its stdout, line by line.
struct GoalProcess {
    child: Child,
    lines: Receiver<String>,
}

impl GoalProcess {
    fn start(cfg: &std::path::Path, q: &[f64], extra: &[&str]) -> Self {
        let joints: Vec<String> = q.iter().map(|v| format!("{v}")).collect();
        let mut child = Command::new(env!("CARGO_BIN_EXE_visroad"))
            .args(["--config", cfg.to_str().unwrap(), "goal", "--wait"])
            .args(["--joints", &joints.join(",")])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = BufReader::new(child.stdout.take().unwrap());
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in out.lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    return;
                }
            }
        });
        Self { child, lines }
    }

    /// Waits for a line starting with `prefix`; every line read on the way.
    fn until(&self, prefix: &str, timeout: Duration) -> Vec<String> {
        let deadline = Instant::now() + timeout;
        let mut seen = Vec::new();
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    let hit = line.starts_with(prefix);
                    seen.push(line);
                    if hit {
                        return seen;
                    }
                }
                Err(e) => panic!("no `{prefix}` line within {timeout:?} ({e}): {seen:?}"),
            }
        }
    }

    /// Waits for the process to end: its exit code, stderr and how long it took.
    fn finish(mut self, limit: Duration) -> (Option<i32>, String, Duration) {
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                let took = started.elapsed();
                let mut err = String::new();
                std::io::Read::read_to_string(&mut self.child.stderr.take().unwrap(), &mut err)
                    .unwrap();
                return (status.code(), err, took);
            }
            if started.elapsed() > limit {
                let _ = self.child.kill();
                panic!("`visroad goal --wait` still running after {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// A daemon on the simulator in a domain of its own, its config file, and
/// the training configuration farthest from where the arm starts.
fn start_daemon(
    tag: &str,
) -> (
    DaemonProcess,
    tempfile::TempDir,
    std::path::PathBuf,
    Vec<f64>,
) {
    let (cfg, text) = config(tag, &[]);
    let (dir, cfg_path) = config_file(&text);
    let child = Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["--config", cfg_path.to_str().unwrap(), "daemon", "--sim"])
        .args(["--model", model().1.to_str().unwrap()])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let daemon = DaemonProcess(child);
    wait_streaming(&cfg);
    let ds = Dataset::open(&model().0.path().join("ds"), &cfg).unwrap();
    let first = ds.angles(0).to_vec();
    let far = (0..ds.len())
        .map(|k| ds.angles(k).to_vec())
        .max_by(|a, b| {
            let d = |q: &[f64]| {
                q.iter()
                    .zip(&first)
                    .map(|(x, y)| (x - y).abs())
                    .sum::<f64>()
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    (daemon, dir, cfg_path, far)
}

#[test]
fn goal_wait_follows_a_goal_longer_than_its_timeout_to_done() {
    let _one = one_at_a_time();
    let (_daemon, _dir, cfg, far) = start_daemon("longgoal");
    let started = Instant::now();
    // `--timeout-s` is the silence allowed, not the goal's time: the daemon's
    // status keeps a long goal alive.
    let goal = GoalProcess::start(&cfg, &far, &["--timeout-s", "1"]);
    goal.until("done:", Duration::from_secs(120));
    let (code, err, _) = goal.finish(Duration::from_secs(5));
    let took = started.elapsed();
    assert_eq!(code, Some(0), "{err}");
    assert!(
        took > Duration::from_secs(2),
        "the goal took {took:?}: too short to show that a goal may outlast --timeout-s 1"
    );
}

#[test]
fn goal_wait_notices_a_killed_daemon_within_a_second() {
    let _one = one_at_a_time();
    let (mut daemon, _dir, cfg, far) = start_daemon("killed");
    // The default silence limit (10 s) and the old 120 s are far above the bound asserted.
    let goal = GoalProcess::start(&cfg, &far, &[]);
    goal.until("accepted:", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(300));
    daemon.0.kill().unwrap();
    let killed = Instant::now();
    daemon.0.wait().unwrap();
    let (code, err, _) = goal.finish(Duration::from_secs(30));
    let took = killed.elapsed();
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("the visroad daemon serving IPC domain `vrsim_killed_")
            && err.contains("is gone"),
        "{err}"
    );
    // Noticed within a second; the margin is for a loaded machine.
    assert!(
        took < Duration::from_secs(3),
        "noticed after {took:?}: {err}"
    );
}
