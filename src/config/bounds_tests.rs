//! Tests of the bounds on every configured quantity that becomes a
//! `Duration` or sizes work: each value outside its bound is refused,
//! naming the key and the bound.

use super::*;

/// The embedded configuration with the dotted `key` set to `v`.
fn set(key: &str, v: toml::Value) -> Result<Config, ConfigError> {
    let mut root: toml::Table = DEFAULT_TOML.parse().unwrap();
    let (path, last) = key.rsplit_once('.').unwrap();
    let mut t = &mut root;
    for part in path.split('.') {
        t = t[part].as_table_mut().unwrap();
    }
    assert!(t.contains_key(last), "{key} is not in the default");
    t.insert(last.into(), v);
    Config::from_toml(
        &toml::to_string(&root).unwrap(),
        ConfigSource::File("b.toml".into()),
    )
}

/// `key = v` is refused with a message naming the key and containing `bound`.
#[track_caller]
fn refused(key: &str, v: impl Into<toml::Value>, bound: &str) {
    let v = v.into();
    let msg = match set(key, v.clone()) {
        Ok(_) => panic!("{key} = {v} was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains(&format!("key `{key}`")) && msg.contains(bound),
        "{key} = {v}: {msg}"
    );
}

/// Every key of `t` (dotted, from `prefix`), tables and arrays of tables walked.
fn keys(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = format!("{prefix}{k}");
        match v {
            toml::Value::Table(sub) => keys(&format!("{key}."), sub, out),
            toml::Value::Array(a) => {
                for sub in a.iter().filter_map(toml::Value::as_table) {
                    keys(&format!("{key}."), sub, out);
                }
            }
            _ => out.push(key),
        }
    }
}

#[test]
fn every_seconds_key_of_the_default_is_bounded() {
    let cfg = Config::embedded().unwrap();
    let bounded: Vec<&str> = cfg.seconds_keys().iter().map(|k| k.0).collect();
    let mut all = Vec::new();
    keys("", &DEFAULT_TOML.parse().unwrap(), &mut all);
    // `_s` is seconds; `_deg_s` and `_mm_s` are speeds.
    let seconds = all
        .iter()
        .filter(|k| k.ends_with("_s") && !k.ends_with("_deg_s") && !k.ends_with("_mm_s"));
    for key in seconds {
        assert!(
            bounded.contains(&key.as_str()),
            "{key} gives seconds but is missing from Config::seconds_keys"
        );
    }
}

#[test]
fn seconds_keys_refuse_nan_infinity_huge_and_negative_values() {
    let cfg = Config::embedded().unwrap();
    for (key, _, limit) in cfg.seconds_keys() {
        let bound = format!("{}..={} seconds", limit.min_s, limit.max_s);
        for v in [f64::NAN, f64::INFINITY, 1e300, -1.0, limit.max_s * 2.0] {
            refused(key, v, &bound);
        }
        if limit.min_s > 0.0 {
            refused(key, 0.0, &bound);
        }
    }
}

#[test]
fn rates_refuse_periods_no_duration_can_hold() {
    refused("sim.fps", 1e-300, "0.1..=1000 Hz");
    refused("sim.fps", f64::NAN, "0.1..=1000 Hz");
    refused("capture.fps", 1e-300, "0.1..=1000 Hz");
    refused("record.joints_hz", 1e-300, "0.01..=100 Hz");
}

#[test]
fn millisecond_timeouts_cannot_overflow_an_instant() {
    for key in [
        "crs.probe_timeout_ms",
        "crs.query_timeout_ms",
        "serial.write_timeout_ms",
    ] {
        refused(key, i64::MAX, "1..=86400000 ms");
        refused(key, 0, "1..=86400000 ms");
    }
}

#[test]
fn steps_and_counts_that_size_work_or_memory_are_bounded() {
    refused("plan.max_step_deg", 1e-9, "0.1..=180 degrees");
    refused("plan.max_step_deg", f64::NAN, "0.1..=180 degrees");
    refused("plan.check_step_deg", 1e-9, "0.05..=30 degrees");
    refused(
        "plan.joint_weights",
        toml::Value::Array(vec![1e300.into(); 3]),
        "0.001..=1000",
    );
    refused("plan.neighbours", 1_000_000_000, "1..=1000");
    refused("plan.clusters", 1_000_000, "1..=4096");
    refused("plan.kmeans_max_iterations", i64::MAX, "1..=100000");
    refused("plan.connect_candidates", 0, "1..=1000");
    refused("plan.seen_radius_deg", 0.0, "0.1..=10000 degrees");
    refused("plan.shortcut_deviation_deg", -1.0, "0..=10000 degrees");
    refused("learn.hyper_subset", 1_000_000, "0..=10000");
    refused("learn.gplvm.inducing", 1_000_000, "0..=10000");
    refused("learn.sgplvm.max_iters", i64::MAX, "0..=100000");
    refused("learn.variance_neighbors", 1_000_000, "0..=10000");
    refused("dataset.frames_per_configuration", 1_000_000, "2..=10000");
    refused("crs.stall_polls", 1_000_000, "1..=1000");
    refused("capture.reopen_attempts", 1_000_000, "0..=100");
}

#[test]
fn report_space_is_joints_or_image_and_a_model_without_the_key_clusters_joints() {
    use crate::config::ReportSpace;
    assert_eq!(
        Config::embedded().unwrap().plan.report_space,
        ReportSpace::Joints
    );
    let image = set("plan.report_space", "image".into()).unwrap();
    assert_eq!(image.plan.report_space, ReportSpace::Image);
    let line = DEFAULT_TOML
        .lines()
        .find(|l| l.starts_with("report_space"))
        .unwrap();
    // Through the layers, as every command reads a file.
    let bad = DEFAULT_TOML.replace(line, "report_space = \"pixels\"");
    let msg = Config::from_stored_toml(&bad, ConfigSource::File("b.toml".into()))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("key `plan.report_space`") && msg.contains("expected `joints` or `image`"),
        "{msg}"
    );
    // The configuration stored in a model trained before the key existed.
    let old = DEFAULT_TOML.replace(line, "");
    let stored = Config::from_stored_toml(&old, ConfigSource::Embedded).unwrap();
    assert_eq!(stored.plan.report_space, ReportSpace::Joints);
}
