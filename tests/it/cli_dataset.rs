//! `visroad dataset synth`, `dataset coverage` and `visroad sim render`
//! through the binary: layouts, limits, byte-identical reruns, and exit
//! codes on bad configs.

use crate::common::{fails, ok, visroad};

use std::path::Path;

use visroad::config::Config;

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn tree_bytes(root: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn synth_writes_a_complete_dataset_within_limits() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    let o = visroad(&[
        "-q",
        "dataset",
        "synth",
        "--out",
        out.to_str().unwrap(),
        "--n",
        "300",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for cam in ["cam0", "cam1"] {
        assert_eq!(files(&out.join(cam)).len(), 300);
        assert_eq!(files(&out.join("masks").join(cam)).len(), 300);
    }
    assert_eq!(files(&out.join("background")), vec!["cam0.png", "cam1.png"]);
    let cfg = Config::embedded().unwrap();
    let ds = visroad::dataset::Dataset::open(&out, &cfg).unwrap();
    assert_eq!(ds.len(), 300);
    assert!(ds.has_masks() && ds.has_background());
    for k in 0..ds.len() {
        assert!(
            cfg.arm.within_limits(ds.angles(k)),
            "row {k}: {:?}",
            ds.angles(k)
        );
        for (j, joint) in cfg.arm.learned_joints().enumerate() {
            let [lo, hi] = joint.learn_range();
            assert!((lo..=hi).contains(&ds.angles(k)[j]));
        }
    }
    assert_eq!(ds.frame(1, 299).unwrap().width(), 640);
    // A second run into the same folder is refused, not overwritten.
    let again = visroad(&[
        "-q",
        "dataset",
        "synth",
        "--out",
        out.to_str().unwrap(),
        "--n",
        "3",
    ]);
    assert!(fails(&again).contains("--force"));
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: &str, mode: &str| {
        let out = tmp.path().join(name);
        let o = visroad(&[
            "-q",
            "dataset",
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--n",
            "24",
            "--mode",
            mode,
            "--seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        tree_bytes(&out)
    };
    for mode in ["sequence", "random"] {
        let a = run(&format!("a-{mode}"), "5", mode);
        assert_eq!(
            a,
            run(&format!("b-{mode}"), "5", mode),
            "{mode}: same seed must give identical files"
        );
        let c = run(&format!("c-{mode}"), "6", mode);
        let csv =
            |t: &[(String, Vec<u8>)]| t.iter().find(|(n, _)| n == "joints.csv").unwrap().1.clone();
        assert_ne!(
            csv(&a),
            csv(&c),
            "{mode}: another seed must give other angles"
        );
    }
}

#[test]
fn render_writes_four_pngs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = visroad(&[
        "sim",
        "render",
        "--joints",
        "0,0,0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        files(&out),
        vec!["cam0.png", "cam1.png", "mask0.png", "mask1.png"]
    );
    let bad = visroad(&[
        "sim",
        "render",
        "--joints",
        "0,0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(fails(&bad).contains("expected 3"));
    let outside = visroad(&[
        "sim",
        "render",
        "--joints",
        "0,95,0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(fails(&outside).contains("shoulder"));
}

fn broken_config(tmp: &Path, from: &str, to: &str) -> String {
    let text = visroad::config::DEFAULT_TOML.replacen(from, to, 1);
    assert_ne!(text, visroad::config::DEFAULT_TOML);
    let path = tmp.join("broken.toml");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn broken_configs_exit_2_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    let cases = [
        ("dwell_s = 0.2", "dwell_s = 0.2\nwobble = 1", "wobble"),
        (
            "limits_deg = [-110.0, 110.0]",
            "limits_deg = [110.0, -110.0]",
            "arm.joints[2].limits_deg",
        ),
        ("learned = [0, 1, 2]", "learned = [0, 1, 9]", "arm.learned"),
        (
            "cover_candidates = 32",
            "cover_candidates = 0",
            "dataset.cover_candidates",
        ),
        ("tour = \"cover\"", "tour = \"spiral\"", "spiral"),
    ];
    for (from, to, key) in cases {
        let cfg = broken_config(tmp.path(), from, to);
        let o = visroad(&[
            "--config",
            &cfg,
            "dataset",
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--n",
            "3",
        ]);
        assert_eq!(o.status.code(), Some(2), "{key}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(key) && err.contains("broken.toml"),
            "{key}: {err}"
        );
    }
    assert!(!out.exists(), "nothing is written with a broken config");
}

#[test]
fn coverage_reports_nearest_training_pose_distances_and_names_a_missing_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    let synth = |name: &str, seed: &str| {
        let dir = tmp.path().join(name);
        let d = dir.to_str().unwrap();
        ok(&visroad(&[
            "-q", "dataset", "synth", "--out", d, "--n", "6", "--mode", "random", "--seed", seed,
        ]));
        dir
    };
    let (a, b) = (synth("a", "1"), synth("b", "2"));
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let json = |x: &str, y: &str| -> serde_json::Value {
        let out = ok(&visroad(&[
            "-q",
            "dataset",
            "coverage",
            "--dataset",
            x,
            "--against",
            y,
            "--json",
        ]));
        serde_json::from_str(&out).unwrap()
    };
    assert_eq!(json(a, a)["max_deg"], 0.0, "every pose is its own nearest");
    let v = json(a, b);
    let (mean, median, p90, max) = (
        v["mean_deg"].as_f64().unwrap(),
        v["median_deg"].as_f64().unwrap(),
        v["p90_deg"].as_f64().unwrap(),
        v["max_deg"].as_f64().unwrap(),
    );
    assert!(
        mean > 0.0 && median <= p90 && p90 <= max && mean <= max,
        "{v}"
    );
    assert_eq!(
        (v["n_train"].as_u64(), v["n_test"].as_u64()),
        (Some(6), Some(6))
    );
    let missing = tmp.path().join("nowhere");
    let o = visroad(&[
        "dataset",
        "coverage",
        "--dataset",
        a,
        "--against",
        missing.to_str().unwrap(),
    ]);
    assert!(fails(&o).contains("nowhere"));
}

#[test]
fn usage_errors_exit_2_and_help_lists_commands() {
    assert_eq!(
        visroad(&["dataset", "synth", "--n", "3"]).status.code(),
        Some(2)
    );
    assert_eq!(visroad(&["frobnicate"]).status.code(), Some(2));
    let help = visroad(&["--help"]);
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    for cmd in ["dataset", "sim", "bench"] {
        assert!(text.contains(cmd), "{text}");
    }
}
