//! What the integration tests that run the `visroad` binary share.
#![allow(dead_code)] // each test binary uses its own part of this module

use std::process::{Command, Output};

/// Runs the binary under test with `args`.
pub fn visroad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(args)
        .output()
        .expect("run visroad")
}

/// The run's stdout, after asserting it succeeded (its stderr otherwise).
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}
