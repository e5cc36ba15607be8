//! `visroad train` storing the roadmap, `visroad plan` and `visroad bench
//! plan` through the binary, on a small simulated dataset: JSON keys,
//! waypoint limits and steps, obstacles from masks and from frames, plots,
//! the seen region, and refusals with exit code 2.
//!
//! The model's 300 pairs leave most of joint space farther than
//! `plan.seen_radius_deg` from a node, so queries not about the seen region
//! ask for their goal with `--allow-unseen`.

use crate::common::{
    fails, farthest_free_configuration, ok, remove_at_exit, trained_model, visroad,
};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use visroad::config::Config;
use visroad::imageio::write_gray;
use visroad::kinematics::collision::touches_box;
use visroad::kinematics::forward;
use visroad::learn::Model;
use visroad::plan::simulated::{WORKSPACE_BOX, obstacle_silhouettes};
use visroad::plan::{ROADMAP_TAG, Roadmap};
use visroad_camera::GrayImage;

/// A model trained on 300 simulated pairs, shared by the tests.
fn model() -> &'static (PathBuf, PathBuf) {
    static MODEL: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    MODEL.get_or_init(|| {
        let (tmp, m, out) = trained_model(300, &["--masks"]);
        assert!(out.contains("roadmap: "), "{out}");
        (remove_at_exit(tmp), m)
    })
}

fn model_path() -> &'static str {
    model().1.to_str().unwrap()
}

fn plan_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "-q",
        "plan",
        "--model",
        model_path(),
        "--json",
        "--allow-unseen",
    ];
    args.extend_from_slice(extra);
    serde_json::from_str(&ok(&visroad(&args))).unwrap()
}

#[test]
fn train_stores_the_roadmap_over_the_training_configurations() {
    let m = Model::load(&model().1).unwrap();
    let bounds = Config::embedded().unwrap().arm.file_angle_bounds();
    let rm = Roadmap::from_bytes(&m.extra[&ROADMAP_TAG], &bounds).unwrap();
    assert_eq!(rm.len(), m.nodes.len());
    assert_eq!(rm.node(7), m.nodes.row(7));
}

#[test]
fn plan_prints_the_issue_keys_and_bounded_waypoints_on_both_graphs() {
    let cfg = Config::embedded().unwrap();
    // The report graph's hops between the clusters of 300 nodes are longer
    // than the seen radius covers; here the region is off (tested below).
    let tmp = tempfile::tempdir().unwrap();
    let open = tmp.path().join("open.toml");
    let text = visroad::config::DEFAULT_TOML
        .replace("seen_radius_deg = 15.0", "seen_radius_deg = 10000.0");
    assert_ne!(text, visroad::config::DEFAULT_TOML);
    std::fs::write(&open, text).unwrap();
    for graph in ["knn", "report"] {
        let out = ok(&visroad(&[
            "-q",
            "--config",
            open.to_str().unwrap(),
            "plan",
            "--model",
            model_path(),
            "--json",
            "--from-joints",
            "-30,10,-20",
            "--to-joints",
            "35,-10,25",
            "--graph",
            graph,
        ]));
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        keys.sort();
        assert_eq!(
            keys,
            [
                "duration_s",
                "graph",
                "length_deg",
                "max_node_distance_deg",
                "max_sigma_deg",
                "nodes",
                "straight_deg",
                "waypoints"
            ]
        );
        assert!(v["max_sigma_deg"].is_null());
        let straight = 65.0f64.hypot(20.0).hypot(45.0);
        assert!((v["straight_deg"].as_f64().unwrap() - straight).abs() < 1e-9);
        assert!(v["max_node_distance_deg"].as_f64().unwrap() > 0.0);
        assert_eq!(v["graph"], graph);
        assert!(!v["nodes"].as_array().unwrap().is_empty());
        let mut prev = vec![-30.0, 10.0, -20.0];
        for w in v["waypoints"].as_array().unwrap() {
            let q: Vec<f64> = w
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_f64().unwrap())
                .collect();
            for (j, joint) in cfg.arm.learned_joints().enumerate() {
                assert!(q[j] >= joint.limits_deg[0] && q[j] <= joint.limits_deg[1]);
                assert!((q[j] - prev[j]).abs() <= cfg.plan.max_step_deg + 1e-9);
            }
            prev = q;
        }
        assert_eq!(prev, vec![35.0, -10.0, 25.0]);
        assert!(v["length_deg"].as_f64().unwrap() >= 65.0f64.hypot(20.0).hypot(45.0) - 1e-6);
        assert!(v["duration_s"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn refusals_exit_with_2_and_say_why() {
    let o = visroad(&[
        "plan",
        "--model",
        model_path(),
        "--from-joints",
        "0,0,0",
        "--to-joints",
        "0,95,0",
    ]);
    let err = fails(&o);
    assert!(
        err.contains("goal shoulder = 95° is outside its limits"),
        "{err}"
    );

    // A keep-out wall through the whole range between start and goal.
    let tmp = tempfile::tempdir().unwrap();
    let wall = tmp.path().join("wall.toml");
    let text = visroad::config::DEFAULT_TOML.replace(
        "# [[plan.keep_out]]\n# min_deg = [20.0, 10.0, -90.0]\n# max_deg = [40.0, 45.0, 0.0]",
        "[[plan.keep_out]]\nmin_deg = [-5.0, -90.0, -110.0]\nmax_deg = [5.0, 90.0, 110.0]",
    );
    assert_ne!(text, visroad::config::DEFAULT_TOML);
    std::fs::write(&wall, text).unwrap();
    let w = wall.to_str().unwrap();
    let run = |from: &str, to: &str| {
        visroad(&[
            "--config",
            w,
            "plan",
            "--model",
            model_path(),
            "--from-joints",
            from,
            "--to-joints",
            to,
            "--allow-unseen",
        ])
    };
    let o = run("-30,0,0", "30,0,0");
    assert!(fails(&o).contains("unreachable"));
    let o = run("0,0,0", "30,0,0");
    let err = fails(&o);
    assert!(
        err.contains("start is in a blocked region") && err.contains("keep-out"),
        "{err}"
    );
}

fn write_masks(dir: &Path, masks: &[visroad::plan::PackedMask; 2]) -> [PathBuf; 2] {
    [0, 1].map(|c| {
        let m = &masks[c];
        let px: Vec<u8> = (0..m.height())
            .flat_map(|y| (0..m.width()).map(move |x| (x, y)))
            .map(|(x, y)| if m.get(x, y) { 255 } else { 0 })
            .collect();
        let p = dir.join(format!("obstacle{c}.png"));
        write_gray(&p, &GrayImage::from_vec(m.width(), m.height(), px).unwrap()).unwrap();
        p
    })
}

#[test]
fn obstacle_masks_block_a_node_inside_the_box_and_plots_are_written() {
    let cfg = Config::embedded().unwrap();
    let m = Model::load(&model().1).unwrap();
    let arm = &cfg.arm;
    let nodes: Vec<&[f64]> = m.nodes.rows().collect();
    // Training configurations that meet the box, and ones leaning away from
    // it (no link reaches x = 0.1 m, the box starts at 0.3 m).
    let inside = nodes
        .iter()
        .find(|q| touches_box(arm, &arm.full_joints(q), &WORKSPACE_BOX.aabb()))
        .expect("the dataset reaches into the box");
    let away = |q: &[f64]| {
        let caps = forward(arm, &arm.full_joints(q)).capsules(&arm.radii_m);
        caps.iter().all(|c| c.a.x.max(c.b.x) + c.radius < 0.1)
    };
    // Both ends on one stretch of the tour that stays away from the box (the
    // nodes are in filming order), so a free path between them exists: a
    // small tour's other stretches may sit behind nodes the box blocks.
    let stretch: Vec<&&[f64]> = nodes
        .iter()
        .skip_while(|q| !away(q))
        .take_while(|q| away(q))
        .collect();
    assert!(
        stretch.len() >= 2,
        "{} configurations lean away",
        stretch.len()
    );
    let deg = |q: &[f64]| {
        q.iter()
            .map(|a| format!("{a}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let tmp = tempfile::tempdir().unwrap();
    let masks = write_masks(tmp.path(), &obstacle_silhouettes(&cfg, &[WORKSPACE_BOX]));
    let (m0, m1) = (masks[0].to_str().unwrap(), masks[1].to_str().unwrap());
    let plots = tmp.path().join("plots");
    let p = plots.to_str().unwrap();
    let (a, b) = (deg(stretch[0]), deg(stretch[stretch.len() - 1]));
    let out = ok(&visroad(&[
        "plan",
        "--model",
        model_path(),
        "--from-joints",
        &a,
        "--to-joints",
        &b,
        "--obstacle-masks",
        m0,
        m1,
        "--plots",
        p,
    ]));
    assert!(out.contains("waypoints"), "{out}");
    for f in ["roadmap.png", "filmstrip.png", "obstacle.png"] {
        assert!(plots.join(f).is_file(), "{f}");
    }
    let o = visroad(&[
        "plan",
        "--model",
        model_path(),
        "--from-joints",
        &a,
        "--to-joints",
        &deg(inside),
        "--obstacle-masks",
        m0,
        m1,
    ]);
    let err = fails(&o);
    assert!(err.contains("goal is in a blocked region"), "{err}");
}

#[test]
fn ends_and_obstacles_from_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    let rs = r.to_str().unwrap();
    ok(&visroad(&[
        "-q",
        "sim",
        "render",
        "--joints",
        "20,10,-10",
        "--out",
        rs,
    ]));
    let (c0, c1) = (r.join("cam0.png"), r.join("cam1.png"));
    let (c0, c1) = (c0.to_str().unwrap(), c1.to_str().unwrap());
    let v = plan_json(&["--from-images", c0, c1, "--to-joints", "-20,0,0"]);
    assert_eq!(v["graph"], "knn");
    // The arm's own frames as obstacle frames: the arm explains the
    // foreground, so nothing far from it is blocked.
    let v = plan_json(&[
        "--from-joints",
        "-40,0,-20",
        "--to-joints",
        "-40,10,20",
        "--obstacle-images",
        c0,
        c1,
    ]);
    assert!(!v["waypoints"].as_array().unwrap().is_empty());
}

#[test]
fn bench_plan_prints_the_issue_keys() {
    let out = ok(&visroad(&[
        "-q",
        "bench",
        "plan",
        "--model",
        model_path(),
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "build_ms",
            "graph",
            "query_ms_p50",
            "query_ms_p95",
            "query_obstacle_ms_p50",
            "report_space"
        ]
    );
    assert_eq!(v["report_space"], "joints");
    assert!(v["build_ms"].as_f64().unwrap() > 0.0);
    assert!(v["query_ms_p50"].as_f64().unwrap() <= v["query_ms_p95"].as_f64().unwrap());
}

/// The free configuration of a coarse grid farthest from the model's nodes,
/// with that distance, as `--to-joints` takes it.
fn farthest_from_the_nodes() -> (f64, String) {
    let cfg = Config::embedded().unwrap();
    let m = Model::load(&model().1).unwrap();
    let rm = Roadmap::from_bytes(&m.extra[&ROADMAP_TAG], &cfg.arm.file_angle_bounds()).unwrap();
    let (d, q) = farthest_free_configuration(&cfg, &rm);
    let q: Vec<String> = q.iter().map(|a| a.to_string()).collect();
    (d, q.join(","))
}

#[test]
fn an_unseen_goal_is_refused_unless_asked_for_and_sigma_is_reported() {
    let (d, goal) = farthest_from_the_nodes();
    let radius = Config::embedded().unwrap().plan.seen_radius_deg;
    assert!(d > radius, "{d}");
    let m = Model::load(&model().1).unwrap();
    let start: Vec<String> = m.nodes.row(40).iter().map(|a| a.to_string()).collect();
    let start = start.join(",");
    let o = visroad(&[
        "plan",
        "--model",
        model_path(),
        "--from-joints",
        &start,
        "--to-joints",
        &goal,
    ]);
    let err = fails(&o);
    assert!(
        err.contains("outside plan.seen_radius_deg") && err.contains("--allow-unseen"),
        "{err}"
    );
    let v = plan_json(&["--from-joints", &start, "--to-joints", &goal]);
    assert!(v["max_node_distance_deg"].as_f64().unwrap() >= d - 1e-6);
    // Between two neighbouring training configurations: seen, and the
    // model's σ along the rendered waypoints is reported.
    let next: Vec<String> = m.nodes.row(44).iter().map(|a| a.to_string()).collect();
    let mut args = vec![
        "-q",
        "plan",
        "--model",
        model_path(),
        "--json",
        "--sigma",
        "--from-joints",
        &start,
    ];
    let next = next.join(",");
    args.extend(["--to-joints", &next]);
    let v: serde_json::Value = serde_json::from_str(&ok(&visroad(&args))).unwrap();
    assert!(v["max_node_distance_deg"].as_f64().unwrap() <= radius);
    let sigma = v["max_sigma_deg"].as_f64().unwrap();
    assert!(sigma > 0.0 && sigma.is_finite(), "{sigma}");
}

/// The `estimate --json` angles of a frame pair.
fn estimated(frames: &[PathBuf; 2]) -> Vec<f64> {
    let out = ok(&visroad(&[
        "-q",
        "estimate",
        "--model",
        model_path(),
        "--images",
        frames[0].to_str().unwrap(),
        frames[1].to_str().unwrap(),
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    v["angles_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect()
}

#[test]
fn plan_between_test_points_goes_to_the_estimate_of_the_goals_frames_and_names_a_bad_index() {
    let ds = model().0.join("ds");
    let ds_s = ds.to_str().unwrap();
    let m = Model::load(&model().1).unwrap();
    let cfg = visroad::config::Config::from_stored_toml(
        &m.config_toml,
        visroad::config::ConfigSource::Embedded,
    )
    .unwrap();
    let dataset = visroad::dataset::Dataset::open(&ds, &cfg).unwrap();
    let tests = visroad::experiment::model_test_pairs(&cfg, &dataset, &m.nodes).unwrap();
    // 300 pairs split 84/16, as `train` did.
    assert_eq!(tests.len(), 48);
    let frames = |k: usize| [0, 1].map(|cam| dataset.frame_file(cam, tests[k]));
    let (start, goal) = (estimated(&frames(1)), estimated(&frames(40)));
    assert_ne!(start, goal);
    let tmp = tempfile::tempdir().unwrap();
    let plots = tmp.path().join("plots");
    let v = plan_json(&[
        "--from-test",
        "1",
        "--to-test",
        "40",
        "--dataset",
        ds_s,
        "--plots",
        plots.to_str().unwrap(),
    ]);
    let straight: f64 = start
        .iter()
        .zip(&goal)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        (v["straight_deg"].as_f64().unwrap() - straight).abs() < 1e-6,
        "{v}"
    );
    let last: Vec<f64> = v["waypoints"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    for (a, b) in last.iter().zip(&goal) {
        assert!((a - b).abs() < 1e-6, "{last:?} against {goal:?}");
    }
    assert!(plots.join("roadmap.png").is_file());

    // `plan` between test points 0 and `goal` of `dataset`: its stderr, failing.
    let refused = |goal: &str, dataset: &Path| {
        fails(&visroad(&[
            "plan",
            "--model",
            model_path(),
            "--from-test",
            "0",
            "--to-test",
            goal,
            "--dataset",
            dataset.to_str().unwrap(),
        ]))
    };
    let err = refused("48", &ds);
    assert!(
        err.contains("--to-test 48") && err.contains("has 48 test points (0 to 47)"),
        "{err}"
    );
    let err = fails(&visroad(&[
        "plan",
        "--model",
        model_path(),
        "--from-test",
        "0",
        "--to-joints",
        "0,0,0",
    ]));
    assert!(err.contains("--dataset"), "{err}");

    // Another labelling of the same frames (one training angle moved by a
    // hundredth of a degree) is refused, not answered with other pairs.
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    for entry in std::fs::read_dir(&ds).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "joints.csv" {
            std::os::unix::fs::symlink(entry.path(), other.join(entry.file_name())).unwrap();
        }
    }
    let trained = (0..dataset.len()).find(|k| !tests.contains(k)).unwrap();
    let csv = std::fs::read_to_string(ds.join("joints.csv")).unwrap();
    let mut rows: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = rows[trained + 1].split(',').map(str::to_string).collect();
    cells[1] = format!("{}", cells[1].parse::<f64>().unwrap() + 0.01);
    rows[trained + 1] = cells.join(",");
    std::fs::write(other.join("joints.csv"), rows.join("\n") + "\n").unwrap();
    let err = refused("1", &other);
    assert!(err.contains("not split as the model was trained"), "{err}");
}

#[test]
fn train_with_report_space_image_clusters_the_training_inputs_and_plans_on_them() {
    let tmp = tempfile::tempdir().unwrap();
    let image = tmp.path().join("image.toml");
    let text = visroad::config::DEFAULT_TOML
        .replace("report_space = \"joints\"", "report_space = \"image\"")
        .replace("seen_radius_deg = 15.0", "seen_radius_deg = 10000.0");
    assert_ne!(text, visroad::config::DEFAULT_TOML);
    std::fs::write(&image, &text).unwrap();
    let m = tmp.path().join("m.vrm");
    let ds = model().0.join("ds");
    ok(&visroad(&[
        "-q",
        "--config",
        image.to_str().unwrap(),
        "train",
        "--dataset",
        ds.to_str().unwrap(),
        "--masks",
        "--out",
        m.to_str().unwrap(),
    ]));
    let trained = Model::load(&m).unwrap();
    let bounds = Config::embedded().unwrap().arm.file_angle_bounds();
    let rm = Roadmap::from_bytes(&trained.extra[&ROADMAP_TAG], &bounds).unwrap();
    assert_eq!(rm.report_space(), visroad::config::ReportSpace::Image);
    assert_eq!(rm.report().dim(), trained.neighbourhood.dims());
    assert!(rm.report().dim() > 3);
    // The joint-space model of the same pairs clusters otherwise.
    let joints = Model::load(&model().1).unwrap();
    let rj = Roadmap::from_bytes(&joints.extra[&ROADMAP_TAG], &bounds).unwrap();
    assert_ne!(rm.report().assignment(), rj.report().assignment());
    let out = ok(&visroad(&[
        "-q",
        "--config",
        image.to_str().unwrap(),
        "plan",
        "--model",
        m.to_str().unwrap(),
        "--json",
        "--graph",
        "report",
        "--from-joints",
        "-30,10,-20",
        "--to-joints",
        "35,-10,25",
    ]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["graph"], "report");
    assert!(!v["nodes"].as_array().unwrap().is_empty());
}
