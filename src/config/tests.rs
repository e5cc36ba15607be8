//! Tests of loading and validating configurations.

use super::*;

fn with(replace: &str, by: &str) -> Result<Config, ConfigError> {
    assert!(
        DEFAULT_TOML.contains(replace),
        "fixture text {replace:?} not in default"
    );
    Config::from_toml(
        &DEFAULT_TOML.replacen(replace, by, 1),
        ConfigSource::File("t.toml".into()),
    )
}

#[test]
fn embedded_default_is_valid() {
    let cfg = Config::embedded().unwrap();
    assert_eq!(cfg.arm.joints.len(), 6);
    assert_eq!(cfg.arm.learned, vec![0, 1, 2]);
    assert_eq!(cfg.cameras.len(), 2);
    assert!(
        cfg.sim.noise_sigma >= 2.0,
        "the default scene must not be easy"
    );
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let err = with("fps = 30.0", "fps = 30.0\nframerate = 30").unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("framerate"), "{msg}");
    assert!(msg.contains("t.toml"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
}

#[test]
fn limit_min_above_max_is_named() {
    let err = with("limits_deg = [-90.0, 90.0]", "limits_deg = [90.0, -90.0]").unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("arm.joints[1].limits_deg"), "{msg}");
    assert!(msg.contains("greater than max"), "{msg}");
    let line = DEFAULT_TOML
        .lines()
        .position(|l| l.contains("limits_deg = [-90.0, 90.0]"))
        .unwrap()
        + 1;
    assert!(msg.contains(&format!("t.toml:{line}:")), "{msg}");
}

#[test]
fn learned_index_out_of_range_is_named() {
    let err = with("learned = [0, 1, 2]", "learned = [0, 1, 7]").unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("arm.learned") && msg.contains("index 7"),
        "{msg}"
    );
}

#[test]
fn duplicate_learned_index_is_refused() {
    assert!(with("learned = [0, 1, 2]", "learned = [0, 1, 1]").is_err());
}

#[test]
fn learn_range_outside_limits_is_refused() {
    let err = with(
        "learn_range_deg = [-45.0, 45.0]",
        "learn_range_deg = [-95.0, 45.0]",
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("arm.joints[1].learn_range_deg"),
        "{err}"
    );
}

#[test]
fn wrong_type_is_a_parse_error_naming_the_key() {
    let err = with("baud = 38400", "baud = \"fast\"").unwrap_err();
    assert!(matches!(err, ConfigError::Parse { .. }));
    assert!(err.to_string().contains("baud"), "{err}");
}

#[test]
fn a_single_camera_is_refused() {
    let start = DEFAULT_TOML.find("[[cameras]]\nname = \"side\"").unwrap();
    let end = DEFAULT_TOML[start..].find("[serial]").unwrap() + start;
    let text = format!("{}{}", &DEFAULT_TOML[..start], &DEFAULT_TOML[end..]);
    let err = Config::from_toml(&text, ConfigSource::Embedded).unwrap_err();
    assert!(err.to_string().contains("exactly 2"), "{err}");
}

#[test]
fn inverted_obstacle_is_refused() {
    let err = with(
        "[dataset]",
        "[[sim.obstacles]]\nmin_m = [0.5, 0.0, 0.0]\nmax_m = [0.4, 0.2, 0.2]\nalbedo = 90.0\n\n[dataset]",
    )
    .unwrap_err();
    assert!(err.to_string().contains("sim.obstacles[0].min_m"), "{err}");
}

#[test]
fn missing_file_names_the_path() {
    let err = Config::load(Some(Path::new("/nonexistent/visroad.toml"))).unwrap_err();
    assert!(
        err.to_string().contains("/nonexistent/visroad.toml"),
        "{err}"
    );
}

#[test]
fn full_joints_fills_fixed_angles() {
    let cfg = Config::embedded().unwrap();
    let q = cfg.arm.full_joints(&[10.0, 20.0, -30.0]);
    assert_eq!(q, vec![10.0, 20.0, -30.0, 0.0, 30.0, 0.0]);
    assert!(cfg.arm.within_limits(&[10.0, 20.0, -30.0]));
    assert!(!cfg.arm.within_limits(&[10.0, 95.0, -30.0]));
    assert!(!cfg.arm.within_limits(&[10.0, f64::NAN, -30.0]));
    assert!(!cfg.arm.within_limits(&[10.0, 20.0]));
}

#[test]
fn crs_pulse_table_must_cover_every_joint() {
    let err = with(
        "pulses_per_deg = [200.0, 200.0, 200.0, 44.4, 44.4, 22.2]",
        "pulses_per_deg = [200.0, 200.0, 200.0, 44.4, 44.4]",
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("crs.pulses_per_deg") && msg.contains("expected 6 values"),
        "{msg}"
    );
    assert!(msg.contains("t.toml:"), "{msg}");
    let err = with(
        "pulses_per_deg = [200.0, 200.0, 200.0, 44.4, 44.4, 22.2]",
        "pulses_per_deg = [200.0, 0.0, 200.0, 44.4, 44.4, 22.2]",
    )
    .unwrap_err();
    assert!(err.to_string().contains("non-zero"), "{err}");
}

#[test]
fn crs_speeds_and_poses_are_checked() {
    let err = with("speed_percent = 20 ", "speed_percent = 70 ").unwrap_err();
    assert!(err.to_string().contains("crs.speed_percent"), "{err}");
    let err = with(
        "ready_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
        "ready_deg = [0.0, 95.0, 0.0, 0.0, 0.0, 0.0]",
    )
    .unwrap_err();
    assert!(err.to_string().contains("crs.ready_deg"), "{err}");
    let err = with("prompt = \"on_accept\"", "prompt = \"later\"").unwrap_err();
    assert!(err.to_string().contains("prompt"), "{err}");
    let err = with("stop_bits = 1", "stop_bits = 3").unwrap_err();
    assert!(err.to_string().contains("serial.stop_bits"), "{err}");
}

#[test]
fn a_stored_config_lacking_newer_keys_loads_with_their_defaults() {
    let old = DEFAULT_TOML
        .lines()
        .filter(|l| !l.starts_with("position_poll_s") && !l.starts_with("joints_hz"))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("divergence_deg = 6.0", "divergence_deg = 9.5");
    assert!(Config::from_toml(&old, ConfigSource::Embedded).is_err());
    let cfg = Config::from_stored_toml(&old, ConfigSource::Embedded).unwrap();
    let embedded = Config::embedded().unwrap();
    assert_eq!(cfg.daemon.position_poll_s, embedded.daemon.position_poll_s);
    assert_eq!(cfg.daemon.divergence_deg, 9.5, "stored values are kept");
    let bad = old.replace("divergence_deg = 9.5", "divergence_deg = -1.0");
    assert!(Config::from_stored_toml(&bad, ConfigSource::Embedded).is_err());
}

#[test]
fn sgplvm_keys_are_checked() {
    let msg = with("image_dims = 15", "image_dims = 400")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("learn.sgplvm.image_dims") && msg.contains("learn.basis_dims"),
        "{msg}"
    );
    let msg = with("shared = 4 ", "shared = 0 ").unwrap_err().to_string();
    assert!(msg.contains("learn.sgplvm.shared"), "{msg}");
    let msg = with(
        "bc_width = 10.0    # its kernel width, in median nearest-neighbour distances\n",
        "bc_width = -1.0\n",
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("learn.sgplvm.bc_width"), "{msg}");
    let cfg = with("init = \"pca\"", "init = \"cca\"").unwrap();
    assert_eq!(cfg.learn.sgplvm.init, SgplvmInit::Cca);
    let err = with("init = \"pca\"", "init = \"kcca\"").unwrap_err();
    assert!(matches!(err, ConfigError::Parse { .. }));
    assert!(err.to_string().contains("init"), "{err}");
}

#[test]
fn gplvm_refinement_keys_are_checked_when_on() {
    // Off (refine_iters = 0), the other two are not read.
    assert!(with("refine_dims = 40", "refine_dims = 400").is_ok());
    let on = |old: &str, new: &str| {
        assert!(
            DEFAULT_TOML.contains(old),
            "fixture text {old:?} not in default"
        );
        let toml = DEFAULT_TOML
            .replacen("refine_iters = 0", "refine_iters = 5", 1)
            .replacen(old, new, 1);
        Config::from_toml(&toml, ConfigSource::File("t.toml".into()))
    };
    assert!(on("refine_dims = 40", "refine_dims = 40").is_ok());
    let msg = on("refine_dims = 40", "refine_dims = 400")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("learn.gplvm.refine_dims"), "{msg}");
    let msg = on("refine_neighbors = 64", "refine_neighbors = 0")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("learn.gplvm.refine_neighbors"), "{msg}");
}

#[test]
fn live_obstacle_keys_are_read_and_checked_naming_the_key() {
    let cfg = Config::embedded().unwrap();
    assert!(cfg.daemon.live_obstacles, "on by default");
    assert_eq!(cfg.daemon.obstacle_arm_nodes, 2);
    for (line, bad, key) in [
        (
            "obstacle_persist_s = 0.3",
            "obstacle_persist_s = -1.0",
            "daemon.obstacle_persist_s",
        ),
        (
            "obstacle_keep_s = 3.0",
            "obstacle_keep_s = nan",
            "daemon.obstacle_keep_s",
        ),
        (
            "obstacle_min_cells = 12",
            "obstacle_min_cells = 0",
            "daemon.obstacle_min_cells",
        ),
        (
            "obstacle_arm_radius_deg = 8.0",
            "obstacle_arm_radius_deg = 0.0",
            "daemon.obstacle_arm_radius_deg",
        ),
        (
            "obstacle_arm_nodes = 2",
            "obstacle_arm_nodes = 65",
            "daemon.obstacle_arm_nodes",
        ),
        (
            "obstacle_arm_margin_cells = 3",
            "obstacle_arm_margin_cells = 65",
            "daemon.obstacle_arm_margin_cells",
        ),
    ] {
        let err = with(line, bad).unwrap_err();
        assert!(err.to_string().contains(key), "{bad}: {err}");
    }
    let err = with(
        "[dataset]",
        "[[sim.obstacles]]\nmin_m = [0.4, 0.0, 0.0]\nmax_m = [0.5, 0.2, 0.2]\nalbedo = 90.0\nappear_s = -2.0\n\n[dataset]",
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("sim.obstacles[0].appear_s"),
        "{err}"
    );
}
