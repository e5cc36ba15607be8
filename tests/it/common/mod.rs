//! What the integration tests that run the `visroad` binary share.

pub mod bin_daemon;
pub mod sim_daemon;

use std::process::{Command, Output};

/// Runs the binary under test with `args`, on the embedded configuration
/// whatever this machine has in /etc/visroad or ~/.config/visroad.
pub fn visroad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_visroad"))
        .env(visroad::config::layers::SYSTEM_CONFIG_ENV, "")
        .env("XDG_CONFIG_HOME", "/nonexistent")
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

/// The run's stderr, after asserting it failed with exit code 2 (bad input).
#[track_caller]
pub fn fails(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    err
}

/// `dir`, kept until this test binary exits and then removed.
///
/// The models the tests share live in statics, and statics are never
/// dropped: a `TempDir` held in one left its data set behind (566 MB for the
/// daemon tests' model) in the temporary directory on every run, until the
/// disk filled. The directories go to an exit handler instead; libtest
/// leaves through `exit` whether its tests passed or failed.
pub fn remove_at_exit(dir: tempfile::TempDir) -> std::path::PathBuf {
    static DIRS: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    extern "C" fn remove_all() {
        let dirs = DIRS.lock().unwrap_or_else(|e| e.into_inner());
        for d in dirs.iter() {
            let _ = std::fs::remove_dir_all(d);
        }
    }
    let path = dir.keep();
    let mut dirs = DIRS.lock().unwrap_or_else(|e| e.into_inner());
    if dirs.is_empty() {
        // SAFETY: registers a function without arguments that touches
        // only its own static, as atexit requires.
        assert_eq!(unsafe { libc::atexit(remove_all) }, 0, "atexit");
    }
    dirs.push(path.clone());
    path
}

/// A dataset of `n` simulated pairs in `tmp/ds` and a model trained on it
/// (`train` with `train_args` added) in `tmp/m.vrm`; returns the folder, the
/// model's path and what `train` printed.
///
/// Frames are stored as JPEG at quality 95, a third of their PNG size: the
/// shared model's 1500 pairs as PNG (1.6 GB) filled the disk of a CI
/// machine. At quality 90 (a sixth) the model trained on the artefacts
/// strayed far enough from the daemon's clean simulated frames at an unseen
/// pose for supervision to halt a move as `Diverged`.
pub fn trained_model(
    n: usize,
    train_args: &[&str],
) -> (tempfile::TempDir, std::path::PathBuf, String) {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    let m = tmp.path().join("m.vrm");
    let (ds_s, m_s, n_s) = (ds.to_str().unwrap(), m.to_str().unwrap(), n.to_string());
    ok(&visroad(&[
        "-q",
        "dataset",
        "synth",
        "--out",
        ds_s,
        "--n",
        &n_s,
        "--jpeg-quality",
        "95",
    ]));
    let mut args = vec!["-q", "train", "--dataset", ds_s, "--out", m_s];
    args.extend_from_slice(train_args);
    let printed = ok(&visroad(&args));
    (tmp, m, printed)
}

/// The configuration of a coarse grid over the learned joints (20° steps)
/// farthest from every node of `rm` without touching the floor or the arm
/// itself, with its distance (weighted degrees): a goal outside the seen
/// region, for the tests of `Unseen`.
pub fn farthest_free_configuration(
    cfg: &visroad::config::Config,
    rm: &visroad::plan::Roadmap,
) -> (f64, Vec<f64>) {
    let mut best = (0.0, Vec::new());
    for w in (-60..=60).step_by(20) {
        for s in (-40..=40).step_by(20) {
            for e in (-80..=20).step_by(20) {
                let q = vec![w as f64, s as f64, e as f64];
                let free =
                    visroad::kinematics::collision::check(&cfg.arm, &cfg.arm.full_joints(&q))
                        .is_none();
                let d = rm.node_distance(&q);
                if free && d > best.0 {
                    best = (d, q);
                }
            }
        }
    }
    best
}
