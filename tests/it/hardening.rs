//! Issue 23's hardening through the binary: `visroad goal --wait` follows
//! a goal for as long as it takes while the daemon lives, and notices a
//! daemon that was killed within a second instead of waiting out a timeout;
//! another local user can neither command the daemon nor block its own
//! user's clients (docs/security.md).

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
    let ds = Dataset::open(&model().0.join("ds"), &cfg).unwrap();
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

/// `cmd` run as uid/gid 65534 with no groups (`setpriv`), within 60 s.
fn as_nobody(cmd: &[&str]) -> std::process::Output {
    Command::new("timeout")
        .args([
            "60",
            "setpriv",
            "--reuid=65534",
            "--regid=65534",
            "--clear-groups",
        ])
        .args(cmd)
        .output()
        .expect("run setpriv")
}

#[test]
fn another_local_user_can_neither_command_nor_block_the_daemon() {
    use crate::common::sim_daemon::SimDaemon;
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: switching to a second uid needs root");
        return;
    }
    if !std::path::Path::new("/usr/bin/setpriv").exists() {
        eprintln!("skipped: no /usr/bin/setpriv (util-linux)");
        return;
    }
    let d = SimDaemon::start("otheruid", &[]);
    let prefix = d.cfg.daemon.ipc_prefix.clone();
    // A config file the other user can read, in a folder it can enter.
    let (dir, cfg) = config_file(&d.text);
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::set_permissions(&cfg, std::fs::Permissions::from_mode(0o644)).unwrap();
    let bin = env!("CARGO_BIN_EXE_visroad");
    let cfg_s = cfg.to_str().unwrap();
    let far = d.far_goal();
    let joints: Vec<String> = far.iter().map(|v| format!("{v}")).collect();

    let before = d.sim().received().len();
    // Commanding: a goal and a halt as the other user are refused.
    for args in [
        vec![
            bin,
            "--config",
            cfg_s,
            "goal",
            "--wait",
            "--joints",
            &joints.join(","),
        ],
        vec![bin, "--config", cfg_s, "halt"],
    ] {
        let o = as_nobody(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && o.status.code() != Some(124),
            "{:?} as uid 65534: {:?}\n{err}",
            args[3],
            o.status
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let received = d.sim().received().split_off(before);
    assert!(
        !received.iter().any(|r| {
            let l = r.line.trim().to_ascii_uppercase();
            l.starts_with("MOVE") || l == "HALT"
        }),
        "the other user's goal or halt reached the controller: {received:?}"
    );

    // Blocking: overwriting every file of the domain that it can open.
    let script = format!(
        "for f in /dev/shm/{prefix}* /tmp/iceoryx2/*/{prefix}*; do \
           [ -e \"$f\" ] && (printf 'garbage!garbage!' > \"$f\") 2>/dev/null && echo \"wrote $f\"; \
         done; true"
    );
    let o = as_nobody(&["sh", "-c", &script]);
    let wrote = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{:?}", o.status);
    assert!(wrote.trim().is_empty(), "uid 65534 could write: {wrote}");

    // The daemon's own user still commands it, with fresh nodes.
    let client = visroad::daemon::client::IpcClient::connect(&prefix).expect("a new client node");
    let halted = client.halt(2, Duration::from_secs(10)).unwrap();
    assert!(halted.is_some(), "the daemon did not answer the halt");
    let o = Command::new(bin)
        .args(["--config", cfg_s, "halt"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_daemon_makes_its_domains_node_registry_owner_only_and_refuses_a_foreign_one() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    use visroad_ipc::keep_registry_private;
    // Named as iceoryx2 0.10 names them; the hash is the same for every domain.
    let hash = "9204dd183d1c4d8e1ff592a30766ffa6765aa8b5";
    let prefix = format!("vrpriv_{}_", std::process::id());
    let shm = std::path::Path::new("/dev/shm");
    let mine = shm.join(format!("{prefix}{hash}_node.0_10_0.global_mgmt"));
    // Domain `{prefix}x_` starts with `{prefix}` too, and is not this one.
    let other = shm.join(format!("{prefix}x_{hash}_node.0_10_0.global_mgmt"));
    for p in [&mine, &other] {
        std::fs::write(p, b"0123456789abcdef").unwrap();
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o666)).unwrap();
    }
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().mode() & 0o777;
    let secured = keep_registry_private(&prefix).unwrap();
    assert_eq!(secured, vec![mine.clone()]);
    assert_eq!(mode(&mine), 0o600);
    assert_eq!(mode(&other), 0o666);
    std::fs::remove_file(&other).unwrap();

    // A registry another user created is refused, naming it.
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        std::os::unix::fs::chown(&mine, Some(65534), Some(65534)).unwrap();
        let err = keep_registry_private(&prefix).unwrap_err().to_string();
        assert!(
            err.contains(mine.to_str().unwrap()) && err.contains("owned by uid 65534"),
            "{err}"
        );
    } else {
        eprintln!("not root: a registry of another uid not tried");
    }
    std::fs::remove_file(&mine).unwrap();
    // A link in its name is not followed.
    std::os::unix::fs::symlink("/dev/null", &mine).unwrap();
    let err = keep_registry_private(&prefix).unwrap_err().to_string();
    std::fs::remove_file(&mine).unwrap();
    assert!(err.contains("not a plain file"), "{err}");
}
