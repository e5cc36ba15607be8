//! The daemon end to end in sim mode: the simulated controller on a pty,
//! the simulator's cameras rendering its true state, iceoryx2 with a
//! unique prefix per test, clients in this process and in child processes.
//! One daemon runs at a time (the machine renders, estimates and paces the
//! serial line for it in real time).

use crate::common::sim_daemon::{
    SimDaemon, config, config_file, events, follow, learned, model, one_at_a_time as serial,
    unseen_configuration, wait_streaming, wait_until_moving,
};
use crate::common::{ok, visroad};

use std::process::Command;
use std::time::{Duration, Instant};

use visroad::daemon::client::{IpcClient, image_goal, joint_goal};
use visroad::daemon::notify::Notifier;
use visroad::daemon::recorder::Recording;
use visroad::daemon::run::{Daemon, Signals, load_model};
use visroad::dataset::Dataset;
use visroad::rig::Rig;
use visroad::sim::Renderer;
use visroad_crs::sim::{Fault, Trigger};
use visroad_ipc::{
    AbortReason, GoalEvent, GoalResponse, ImageDesc, PixelCode, RejectReason, WireCode,
};

#[test]
fn an_image_goal_is_reached_within_two_degrees() {
    let d = SimDaemon::start("image", &[]);
    let cfg = &d.cfg;
    let daemon = &d.daemon;
    let goal = unseen_configuration(cfg, 11);
    let pair = Renderer::new(cfg).render(&cfg.arm.full_joints(&goal), 7);
    let (header, payload) = image_goal(1, [&pair.frames[0], &pair.frames[1]]);
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let stream = client
        .send_goal(header, &payload)
        .unwrap()
        .expect("a daemon");
    let rs = follow(&stream);
    let ev = events(&rs);
    let why = AbortReason::describe(rs.last().unwrap().reason);
    assert_eq!(ev.first(), Some(&GoalEvent::Accepted), "{ev:?}");
    assert_eq!(ev.last(), Some(&GoalEvent::Done), "{ev:?} ({why})");
    assert!(ev.contains(&GoalEvent::Progress), "{ev:?}");
    let truth = learned(cfg, &daemon.sim().unwrap().joints_deg());
    for (j, (t, g)) in truth.iter().zip(&goal).enumerate() {
        assert!(
            (t - g).abs() <= 2.0,
            "joint {j}: the arm is at {t:.2}°, the goal was {g:.2}° (estimated {:?})",
            &rs[0].goal_deg[..3]
        );
    }
}

#[test]
fn bad_goals_are_rejected_with_their_codes() {
    let d = SimDaemon::start("reject", &[]);
    let cfg = &d.cfg;
    let _daemon = &d.daemon;
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let reason = |rs: &[GoalResponse]| {
        assert_eq!(events(rs), vec![GoalEvent::Rejected]);
        RejectReason::try_from(rs[0].reason).unwrap()
    };
    // Beyond the elbow's limit.
    let s = client
        .send_goal(joint_goal(1, &[0.0, 0.0, 500.0]), &[])
        .unwrap()
        .unwrap();
    assert_eq!(reason(&follow(&s)), RejectReason::OutOfLimits);
    // An MJPEG frame that is not a JPEG.
    let cam = &cfg.cameras[0];
    let mut header = joint_goal(2, &[]);
    header.kind = visroad_ipc::GoalKind::Images as u32;
    header.n_joints = 0;
    let garbage: Vec<u8> = (0..4000u32).map(|i| (i * 7919 % 251) as u8).collect();
    for d in &mut header.images {
        *d = ImageDesc {
            width: cam.width,
            height: cam.height,
            pixel_format: PixelCode::Mjpeg as u32,
            byte_len: 2000,
        };
    }
    let s = client.send_goal(header, &garbage).unwrap().unwrap();
    assert_eq!(reason(&follow(&s)), RejectReason::BadRequest);
    // Image lengths that do not add up to the payload.
    header.images[1].byte_len = 1999;
    let s = client.send_goal(header, &garbage).unwrap().unwrap();
    assert_eq!(reason(&follow(&s)), RejectReason::BadRequest);
}

#[test]
fn controller_silence_mid_path_halts_and_aborts_with_driver_fault() {
    let d = SimDaemon::start("silence", &[]);
    let cfg = &d.cfg;
    let daemon = &d.daemon;
    let sim = daemon.sim().unwrap().clone();
    let goal = d.far_goal();
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let moves_before = sim
        .received()
        .iter()
        .filter(|r| r.line.starts_with("MOVE"))
        .count();
    sim.schedule(
        Trigger::after("MOVE", moves_before + 2, Duration::from_millis(100)),
        Fault::Silence,
    );
    let s = client
        .send_goal(joint_goal(3, &goal), &[])
        .unwrap()
        .unwrap();
    let rs = follow(&s);
    let ev = events(&rs);
    assert_eq!(ev.first(), Some(&GoalEvent::Accepted), "{ev:?}");
    assert_eq!(ev.last(), Some(&GoalEvent::Aborted), "{ev:?}");
    assert_eq!(
        AbortReason::try_from(rs.last().unwrap().reason),
        Ok(AbortReason::DriverFault)
    );
    let halted = sim
        .received()
        .iter()
        .any(|r| r.line.trim().eq_ignore_ascii_case("HALT"));
    assert!(halted, "the driver sent HALT to the silent controller");
}

#[test]
fn visroad_halt_stops_a_moving_arm() {
    let d = SimDaemon::start("halt", &[]);
    let (cfg, daemon) = (&d.cfg, &d.daemon);
    let (_tmp, cfg_path) = config_file(&d.text);
    let sim = daemon.sim().unwrap().clone();
    let goal = d.far_goal();
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let s = client
        .send_goal(joint_goal(4, &goal), &[])
        .unwrap()
        .unwrap();
    let accepted = s.next(Duration::from_secs(30)).unwrap().unwrap();
    assert_eq!(GoalEvent::try_from(accepted.event), Ok(GoalEvent::Accepted));
    wait_until_moving(&sim);
    let out = ok(&visroad(&["--config", cfg_path.to_str().unwrap(), "halt"]));
    assert!(out.contains("halted"), "{out}");
    let rs = follow(&s);
    let last = rs.last().unwrap();
    assert_eq!(GoalEvent::try_from(last.event), Ok(GoalEvent::Aborted));
    assert_eq!(AbortReason::try_from(last.reason), Ok(AbortReason::Halted));
    // HALT decelerates the arm; it must come to rest and stay there.
    let deadline = Instant::now() + Duration::from_secs(3);
    let mut a = sim.joints_deg();
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let b = sim.joints_deg();
        if a == b {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the arm still moves 3 s after the halt"
        );
        a = b;
    }
    std::thread::sleep(Duration::from_millis(400));
    assert_eq!(
        a,
        sim.joints_deg(),
        "the arm moved again after coming to rest"
    );
    let off: f64 = learned(cfg, &a)
        .iter()
        .zip(&goal)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(off > 1.0, "the arm was stopped before its goal");
}

#[test]
fn a_client_killed_mid_request_does_not_stall_the_daemon() {
    let d = SimDaemon::start("kill", &[]);
    let (cfg, daemon) = (&d.cfg, &d.daemon);
    let (_tmp, cfg_path) = config_file(&d.text);
    let sim = daemon.sim().unwrap().clone();
    let goal = d.far_goal();
    let joints = goal
        .iter()
        .map(|a| format!("{a:.3}"))
        .collect::<Vec<_>>()
        .join(",");
    let mut child = Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args([
            "-q",
            "--config",
            cfg_path.to_str().unwrap(),
            "goal",
            "--wait",
            "--joints",
            &joints,
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_until_moving(&sim);
    child.kill().unwrap();
    child.wait().unwrap();
    // The daemon takes the next goal at once (preempting the orphaned one).
    let back = unseen_configuration(cfg, 23);
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let sent = Instant::now();
    let s = client
        .send_goal(joint_goal(5, &back), &[])
        .unwrap()
        .unwrap();
    let first = s.next(Duration::from_secs(10)).unwrap().expect("an answer");
    assert_eq!(GoalEvent::try_from(first.event), Ok(GoalEvent::Accepted));
    assert!(
        sent.elapsed() < Duration::from_secs(8),
        "{:?}",
        sent.elapsed()
    );
    let rs = follow(&s);
    assert_eq!(events(&rs).last(), Some(&GoalEvent::Done));
}

#[test]
fn a_dry_run_gives_a_byte_identical_log() {
    let _one = serial();
    let tmp = tempfile::tempdir().unwrap();
    let p = |name: &str| tmp.path().join(name).to_str().unwrap().to_string();
    ok(&visroad(&[
        "-q",
        "record",
        "--sim",
        "--duration",
        "2",
        "--out",
        &p("rec.mcap"),
    ]));
    let (cfg, _) = config("dry", &[]);
    let ds = Dataset::open(&model().0.join("ds"), &cfg).unwrap();
    let q = |k: usize| {
        ds.angles(k)
            .iter()
            .map(|a| format!("{a:.3}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let pair = Renderer::new(&cfg).render(&cfg.arm.full_joints(ds.angles(300)), 3);
    use visroad::imageio::ImageFile;
    pair.frames[0]
        .write_png(&tmp.path().join("g0.png"))
        .unwrap();
    pair.frames[1]
        .write_png(&tmp.path().join("g1.png"))
        .unwrap();
    std::fs::write(
        tmp.path().join("goals.csv"),
        format!(
            "t_s,goal\n0.2,{}\n0.35,{}\n1.0,g0.png,g1.png\n1.2,0,0,900\n1.5,halt\n",
            q(100),
            q(400)
        ),
    )
    .unwrap();
    let m = model().1.to_str().unwrap().to_string();
    let run = |log: &str| {
        ok(&visroad(&[
            "-q",
            "daemon",
            "--model",
            &m,
            "--dry-run",
            "--recording",
            &p("rec.mcap"),
            "--goals",
            &p("goals.csv"),
            "--out",
            &p(log),
        ]))
    };
    let summary = run("a.jsonl");
    assert!(summary.contains("5 goals"), "{summary}");
    run("b.jsonl");
    let a = std::fs::read(p("a.jsonl")).unwrap();
    assert_eq!(
        a,
        std::fs::read(p("b.jsonl")).unwrap(),
        "the two logs differ"
    );
    let text = String::from_utf8(a).unwrap();
    let count = |needle: &str| text.lines().filter(|l| l.contains(needle)).count();
    assert!(count("\"angles_deg\"") >= 40, "estimates logged");
    let accepted = count("\"plan\"");
    assert!(accepted >= 2, "{text}");
    assert_eq!(
        count("\"execute\""),
        accepted,
        "every plan accepted is streamed"
    );
    // Goal 0 is still moving when goal 1 comes: halted, aborted, replaced.
    assert!(
        text.contains("{\"halt_decided\":\"Preempted\",\"plan_id\":1}"),
        "{text}"
    );
    assert!(
        text.contains("{\"aborted\":\"Preempted\",\"goal\":0,"),
        "{text}"
    );
    assert!(count("\"reached\"") >= 1, "waypoints reached logged");
    assert!(
        text.contains("{\"goal\":3,\"rejected\":\"OutOfLimits\",\"t_s\":1.2,\"why\":\"goal "),
        "the goal beyond the limits is rejected, saying why: {text}"
    );
    // The halt at 1.5 s stops the goal then in flight and is answered.
    assert!(text.contains("\"halt_decided\":\"Halted\""), "{text}");
    assert!(text.contains("\"aborted\":\"Halted\""), "{text}");
    assert!(
        text.contains("{\"aborted_goal\":1,\"halt\":4,\"halted\":1}"),
        "{text}"
    );
    assert!(
        count("\"divergence_deg\"") > 0,
        "divergence from the commanded arm logged"
    );
    assert!(
        text.ends_with("{\"stopped\":true}\n"),
        "the run ends stopped"
    );
}

#[test]
fn a_recorded_session_holds_frames_estimates_serial_joints_goals_and_plans_with_schemas_on_the_wall_clock()
 {
    let _one = serial();
    let (cfg, text) = config("record", &[]);
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("session.mcap");
    let recording = Recording::create(&path, &cfg, &text, "sim", cfg.sim.fps, false).unwrap();
    let rig = Rig::sim(&cfg, Some(Box::new(recording.recorder()))).unwrap();
    let planning = load_model(&model().1).unwrap();
    let daemon = Daemon::start(
        &cfg,
        planning,
        || Ok(rig),
        Notifier::from_env(),
        Signals::Ignore,
        Some(recording),
    )
    .unwrap();
    wait_streaming(&cfg);
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let goal = unseen_configuration(&cfg, 5);
    let s = client
        .send_goal(joint_goal(6, &goal), &[])
        .unwrap()
        .unwrap();
    assert_eq!(events(&follow(&s)).last(), Some(&GoalEvent::Done));
    daemon.shutdown();
    let bytes = std::fs::read(&path).unwrap();
    let mut topics = std::collections::BTreeMap::<String, usize>::new();
    let mut serial = String::new();
    let mut goal_events = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *topics.entry(m.channel.topic.clone()).or_default() += 1;
        if m.channel.topic == "/serial" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            serial.push_str(v["text"].as_str().unwrap());
        }
        if m.channel.topic == "/goal" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            goal_events.push(v["event"].as_str().unwrap().to_string());
        }
    }
    assert_eq!(goal_events.first().map(String::as_str), Some("Accepted"));
    assert_eq!(goal_events.last().map(String::as_str), Some("Done"));
    assert!(topics.get("/plan").copied().unwrap_or(0) >= 1, "{topics:?}");
    let n = |t: &str| topics.get(t).copied().unwrap_or(0);
    assert!(n("/cam0/image") > 10 && n("/cam1/image") > 10, "{topics:?}");
    assert!(n("/estimate") > 10, "{topics:?}");
    assert!(n("/joints") > 5, "controller readings: {topics:?}");
    assert!(n("/status") >= 1, "{topics:?}");
    assert!(
        serial.contains("POINT") && serial.contains("W2"),
        "{serial}"
    );
    // Typed: every channel names its schema; on the wall clock: the
    // timeline starts this century (2025-01-01), not at the machine's boot.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    for c in summary.channels.values() {
        let schema = c
            .schema
            .as_ref()
            .unwrap_or_else(|| panic!("{} has no schema", c.topic));
        assert!(
            !schema.name.is_empty() && !schema.data.is_empty(),
            "{}",
            c.topic
        );
    }
    let start = summary.stats.unwrap().message_start_time;
    assert!(
        start > 1_735_689_600_000_000_000,
        "log times start at {start} ns"
    );
}

#[test]
fn sigterm_halts_answers_the_goal_flushes_the_recording_and_exits_0() {
    let _one = serial();
    let (cfg, text) = config("term", &[]);
    let (tmp, cfg_path) = config_file(&text);
    let rec = tmp.path().join("term.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_visroad"))
        .args(["--config", cfg_path.to_str().unwrap(), "daemon", "--sim"])
        .args(["--model", model().1.to_str().unwrap()])
        .args(["--record", rec.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let ds = Dataset::open(&model().0.join("ds"), &cfg).unwrap();
    let far = ds.angles(ds.len() - 1).to_vec();
    wait_streaming(&cfg);
    let stream = client
        .send_goal(joint_goal(7, &far), &[])
        .unwrap()
        .expect("a daemon");
    let first = stream.next(Duration::from_secs(30)).unwrap().unwrap();
    assert_eq!(GoalEvent::try_from(first.event), Ok(GoalEvent::Accepted));
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: signalling our own child by its pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let status = child.wait().unwrap();
    assert!(status.success(), "exit status {status:?}");
    let rs = follow(&stream);
    let last = rs.last().unwrap();
    assert_eq!(GoalEvent::try_from(last.event), Ok(GoalEvent::Aborted));
    assert_eq!(AbortReason::try_from(last.reason), Ok(AbortReason::Halted));
    let bytes = std::fs::read(&rec).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished recording");
    assert!(summary.stats.unwrap().message_count > 10);
}
