//! `visroad train`, `eval`, `estimate` and `bench model` through the binary
//! on a small synthesized dataset: the whole learning path end to end, and a
//! clear exit-2 error for a corrupt model and for a dataset whose number of
//! learned joints differs from the model's.

use crate::common::{fails, ok, visroad};

use std::path::Path;

fn synth(dir: &Path, n: &str, config: Option<&Path>) {
    let mut args = vec!["-q"];
    if let Some(c) = config {
        args.extend(["--config", c.to_str().unwrap()]);
    }
    args.extend(["dataset", "synth", "--out", dir.to_str().unwrap(), "--n", n]);
    ok(&visroad(&args));
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// `visroad estimate --json` of pair 5 of dataset `ds` with model `m`.
fn estimate(ds: &Path, m: &str) -> serde_json::Value {
    json(&ok(&visroad(&[
        "-q",
        "estimate",
        "--model",
        m,
        "--images",
        ds.join("cam0/000005.png").to_str().unwrap(),
        ds.join("cam1/000005.png").to_str().unwrap(),
        "--json",
    ])))
}

#[test]
fn a_shared_gplvm_model_trains_evaluates_and_estimates() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    synth(&ds, "90", None);
    let d = ds.to_str().unwrap();
    let model = tmp.path().join("s.vrm");
    let m = model.to_str().unwrap();
    let out = ok(&visroad(&[
        "-q",
        "train",
        "--dataset",
        d,
        "--reducer",
        "sgplvm",
        "--out",
        m,
    ]));
    assert!(out.contains("trained sgplvm"), "{out}");
    let plots = tmp.path().join("plots");
    let e = json(&ok(&visroad(&[
        "-q",
        "eval",
        "--dataset",
        d,
        "--model",
        m,
        "--json",
        "--plots",
        plots.to_str().unwrap(),
    ])));
    assert_eq!(e["methods"][0]["name"], "sgplvm");
    assert!(e["methods"][0]["mean_deg"].as_f64().unwrap().is_finite());
    let bytes = std::fs::read(plots.join("latent_sgplvm.png")).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"));
    let est = estimate(&ds, m);
    assert_eq!(est["method"], "sgplvm");
    let sigma = est["sigma_deg"].as_array().unwrap();
    assert_eq!(sigma.len(), 3);
    assert!(sigma.iter().all(|s| s.as_f64().unwrap() > 0.0), "{est}");
}

#[test]
fn train_eval_estimate_and_bench_a_model() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    synth(&ds, "90", None);
    let d = ds.to_str().unwrap();
    let model = tmp.path().join("m.vrm");
    let m = model.to_str().unwrap();
    let out = ok(&visroad(&[
        "-q",
        "train",
        "--dataset",
        d,
        "--reducer",
        "pca",
        "--dims",
        "6",
        "--out",
        m,
    ]));
    assert!(
        out.contains("stages:") && out.contains("front end"),
        "{out}"
    );
    assert!(
        ds.join(".visroad-cache").is_dir(),
        "features were not cached"
    );

    let e = json(&ok(&visroad(&[
        "-q",
        "eval",
        "--dataset",
        d,
        "--model",
        m,
        "--json",
    ])));
    assert_eq!(e["n_train"], 76);
    assert_eq!(e["n_test"], 14);
    assert!(e["protocol"].as_str().unwrap().starts_with("(a)"));
    let r = &e["methods"][0];
    assert_eq!(r["name"], "pca");
    assert_eq!(r["per_joint_mean_deg"].as_array().unwrap().len(), 3);
    assert!(r["mean_deg"].as_f64().unwrap().is_finite());
    assert!(r["fit_s"].is_null());

    let est = estimate(&ds, m);
    assert_eq!(est["angles_deg"].as_array().unwrap().len(), 3);
    assert!(
        est["sigma_deg"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s.as_f64().unwrap() > 0.0)
    );

    let b = json(&ok(&visroad(&[
        "-q",
        "bench",
        "model",
        "--model",
        m,
        "--json",
        "--loads",
        "2",
        "--samples",
        "5",
    ])));
    assert!(b["load_ms"].as_f64().unwrap() > 0.0);

    // 76 training pairs: reduced dimensions below the defaults 80 (and 30, GPLVM).
    let small = tmp.path().join("small.toml");
    std::fs::write(
        &small,
        visroad::config::DEFAULT_TOML
            .replace("\ndims = 80 ", "\ndims = 6 ")
            .replace("\ndims = 30 ", "\ndims = 3 "),
    )
    .unwrap();
    let plots = tmp.path().join("plots");
    let cmp = json(&ok(&visroad(&[
        "-q",
        "--config",
        small.to_str().unwrap(),
        "eval",
        "--dataset",
        d,
        "--compare",
        "knn,pca,lle,gplvm-lle",
        "--masks",
        "--json",
        "--plots",
        plots.to_str().unwrap(),
    ])));
    let names: Vec<&str> = cmp["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["knn", "pca", "lle", "gplvm-lle"]);
    assert!(
        cmp["methods"][3]["transform_us_per_sample"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(cmp["methods"][1]["fit_s"].as_f64().unwrap() > 0.0);
    for f in [
        "pred_vs_truth_knn.png",
        "pred_vs_truth_lle.png",
        "errors.png",
        "train_angles_kmeans.png",
        "latent_pca.png",
        "latent_lle.png",
        "latent_gplvm-lle.png",
    ] {
        let bytes = std::fs::read(tmp.path().join("plots").join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{f} is not a PNG");
    }

    // Segment validation with per-pair CSVs.
    let pts = tmp.path().join("points");
    let v = json(&ok(&visroad(&[
        "-q",
        "--config",
        small.to_str().unwrap(),
        "eval",
        "--dataset",
        d,
        "--compare",
        "knn,pca",
        "--masks",
        "--validation",
        "--validation-segments",
        "--json",
        "--gating",
        "--points",
        pts.to_str().unwrap(),
    ])));
    // Tool-tip errors and the gating report per method, consistent with the pair count.
    for m in v["methods"].as_array().unwrap() {
        let tip = |k: &str| m[k].as_f64().unwrap();
        assert!(tip("tip_mm_mean") <= tip("tip_mm_max") && tip("tip_mm_p95") <= tip("tip_mm_max"));
        assert!(tip("tip_mm_mean") > 0.0, "{m}");
        let g = &m["gating"];
        let n = |k: &str| g[k].as_u64().unwrap();
        assert_eq!(n("pairs"), v["n_test"].as_u64().unwrap(), "{g}");
        assert_eq!(
            n("accepted") + n("uncertain") + n("unseen") + n("ambiguous"),
            n("pairs"),
            "{g}"
        );
        assert!(n("accepted_err_gt5") <= n("accepted"), "{g}");
        for k in ["refused_of_err_gt5", "refused_of_err_lt1"] {
            assert!((0.0..=1.0).contains(&g[k].as_f64().unwrap()), "{k}: {g}");
        }
    }
    let protocol = v["protocol"].as_str().unwrap();
    assert!(protocol.contains("trajectory segments"), "{protocol}");
    let n_val = v["n_test"].as_u64().unwrap() as usize;
    assert!(n_val > 0 && n_val + v["n_train"].as_u64().unwrap() as usize == 76);
    let csv = std::fs::read_to_string(pts.join("points_pca.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head.len(), 1 + 3 * 3 + 2 + 6, "{head:?}");
    assert_eq!(lines.count(), n_val);
    assert!(pts.join("points_knn.csv").exists() && pts.join("train_pca.csv").exists());
    assert!(!pts.join("train_knn.csv").exists());

    // A corrupt model: exit 2, naming the file.
    let mut bytes = std::fs::read(&model).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    let bad = tmp.path().join("bad.vrm");
    std::fs::write(&bad, &bytes).unwrap();
    let o = visroad(&[
        "-q",
        "eval",
        "--dataset",
        d,
        "--model",
        bad.to_str().unwrap(),
    ]);
    let err = fails(&o);
    assert!(err.contains("bad.vrm") && err.contains("corrupt"), "{err}");

    // A dataset of two learned joints against a three-joint model: exit 2.
    let cfg2 = tmp.path().join("two.toml");
    let text = visroad::config::DEFAULT_TOML
        .replace("learned = [0, 1, 2]", "learned = [0, 1]")
        .replace(
            "joint_weights = [1.0, 1.0, 1.0]",
            "joint_weights = [1.0, 1.0]",
        );
    std::fs::write(&cfg2, text).unwrap();
    let ds2 = tmp.path().join("ds2");
    synth(&ds2, "20", Some(&cfg2));
    let o = visroad(&[
        "-q",
        "eval",
        "--dataset",
        ds2.to_str().unwrap(),
        "--model",
        m,
    ]);
    let err = fails(&o);
    assert!(
        err.contains("m.vrm")
            && err.contains("3 learned joints")
            && err.contains("2 learned joints"),
        "{err}"
    );
}

#[test]
fn train_refuses_bad_arguments_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let o = visroad(&[
        "-q",
        "train",
        "--dataset",
        tmp.path().join("none").to_str().unwrap(),
        "--out",
        "x.vrm",
    ]);
    assert!(fails(&o).contains("none"));
    let o = visroad(&["-q", "eval", "--dataset", "x", "--compare", "knn,magic"]);
    assert!(fails(&o).contains("magic"));
}

/// The shared model's data set stores its frames as JPEG: an estimate from
/// one of its pairs reads them as they are and lands near the pair's label.
#[test]
fn estimate_reads_a_jpeg_pair() {
    let (dir, model) = crate::common::sim_daemon::model();
    let ds = dir.join("ds");
    let cfg = visroad::config::Config::embedded().unwrap();
    let data = visroad::dataset::Dataset::open(&ds, &cfg).unwrap();
    let k = 700;
    let frame = |cam: usize| ds.join(format!("cam{cam}/{k:06}.jpg"));
    assert!(
        frame(0).is_file(),
        "{} is not a JPEG frame",
        frame(0).display()
    );
    let est = json(&ok(&visroad(&[
        "-q",
        "estimate",
        "--model",
        model.to_str().unwrap(),
        "--images",
        frame(0).to_str().unwrap(),
        frame(1).to_str().unwrap(),
        "--json",
    ])));
    let got: Vec<f64> = est["angles_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want = data.angles(k);
    let worst = got
        .iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2.0, "estimate {got:?} vs label {want:?}");
}
