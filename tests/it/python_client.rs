//! The Python client example (`examples/python/visroad_goal.py`, on
//! iceoryx2's Python bindings) against `visroad daemon --sim`: a joint goal
//! and a goal image pair, each followed to `Done`. Skipped, saying why,
//! only when no Python with the bindings is found (`make pyclient` makes
//! one in target/py-venv; `VISROAD_PYTHON` names another).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::bin_daemon::BinDaemon;
use crate::common::ok;

fn python() -> Option<PathBuf> {
    let p = std::env::var_os("VISROAD_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/py-venv/bin/python"));
    let works = Command::new(&p)
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    works.then_some(p)
}

/// The client's JSON lines for one goal, after asserting it exited 0 (Done).
fn run_client(py: &Path, prefix: &str, goal: &[&str]) -> Vec<serde_json::Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/python/visroad_goal.py");
    let o = Command::new(py)
        .arg(script)
        .args(["--prefix", prefix, "--timeout-s", "90"])
        .args(goal)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{goal:?}: exit {}; stdout {out}; stderr {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

#[test]
fn the_python_example_reaches_a_joint_goal_and_an_image_goal() {
    let Some(py) = python() else {
        eprintln!(
            "skipped: no Python with iceoryx2's bindings (run `make pyclient`, or set VISROAD_PYTHON)"
        );
        return;
    };
    let d = BinDaemon::start("python");
    let prefix = d.cfg.daemon.ipc_prefix.clone();

    let mut goal = d.start_deg();
    goal[0] += 4.0;
    let angles: Vec<String> = goal.iter().map(|v| format!("{v}")).collect();
    let mut args = vec!["--joints"];
    args.extend(angles.iter().map(String::as_str));
    let lines = run_client(&py, &prefix, &args);
    assert_eq!(lines.first().unwrap()["event"], "Accepted", "{lines:?}");
    assert_eq!(lines.last().unwrap()["event"], "Done", "{lines:?}");

    // An image goal: the views of a pose the shared model was trained on.
    let ds =
        visroad::dataset::Dataset::open(&crate::common::sim_daemon::model().0.join("ds"), &d.cfg)
            .unwrap();
    let pose = ds.angles(700).to_vec();
    let tmp = tempfile::tempdir().unwrap();
    let joints: Vec<String> = pose.iter().map(|v| format!("{v}")).collect();
    let joints = joints.join(",");
    ok(&crate::common::visroad(&[
        "-q",
        "sim",
        "render",
        &format!("--joints={joints}"),
        "--out",
        tmp.path().to_str().unwrap(),
    ]));
    let cam = |c: usize| tmp.path().join(format!("cam{c}.png"));
    let lines = run_client(
        &py,
        &prefix,
        &[
            "--images",
            cam(0).to_str().unwrap(),
            cam(1).to_str().unwrap(),
        ],
    );
    let last = lines.last().unwrap();
    assert_eq!(last["event"], "Done", "{lines:?}");
    let reached: Vec<f64> = last["position_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let worst = reached
        .iter()
        .zip(&pose)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2.0, "reached {reached:?} for the pose {pose:?}");
    assert!(d.stop().success());
}
