//! Runs a test in a network namespace of its own, where the only interface
//! is a loopback with multicast on, so that DDS discovery (UDP multicast)
//! can never leave the machine. The test re-executes its own binary inside
//! `unshare -rn` (an unprivileged user and network namespace) with
//! [`INSIDE`] set; that copy runs the test's body.
//!
//! Shared with the daemon's test through `#[path]`.

use std::process::Command;

/// Set in the copy that runs inside the namespace.
pub const INSIDE: &str = "VISROAD_TEST_IN_NETNS";

/// Brings the namespace's loopback up with multicast, then runs the test.
const SETUP: &str = "ip link set lo up && ip link set lo multicast on && exec \"$@\"";

/// Whether this process is the copy inside the namespace.
pub fn inside() -> bool {
    std::env::var_os(INSIDE).is_some()
}

/// Runs `test` (its full name, as `--exact` takes it) inside a namespace
/// with `env` added, and fails unless it ran and passed there. Returns
/// `false` with a printed reason when this machine allows no unprivileged
/// namespaces (then nothing ran).
pub fn run_inside(test: &str, env: &[(&str, String)]) -> bool {
    // The set-up itself, so that a machine without `ip` skips too.
    let probe = Command::new("unshare")
        .args(["-rn", "sh", "-c", SETUP, "sh", "true"])
        .output();
    if !probe.as_ref().is_ok_and(|o| o.status.success()) {
        eprintln!(
            "skipped: no unprivileged network namespace with a multicast loopback here \
             (`unshare -rn` and `ip` from iproute2): {:?}",
            probe.map(|o| String::from_utf8_lossy(&o.stderr).into_owned())
        );
        return false;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let out = Command::new("unshare")
        .args(["-rn", "sh", "-c", SETUP, "sh"])
        .arg(exe)
        .args(["--exact", test, "--nocapture", "--test-threads", "1"])
        .env(INSIDE, "1")
        .envs(env.iter().map(|(k, v)| (k, v)))
        .output()
        .expect("run unshare");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stderr}");
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{test} inside the namespace: {}\n{stdout}",
        out.status
    );
    true
}
