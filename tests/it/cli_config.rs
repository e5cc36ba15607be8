//! Layered configuration from the command line: a partial file over the
//! embedded default, the system and user files found without `--config`,
//! errors that point into the file that set the bad key, and a daemon run
//! on a three-key file.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use visroad::config::{ConfigSource, layers};
use visroad::daemon::client::{IpcClient, joint_goal};
use visroad_ipc::{GoalEvent, GoalResponse};

use crate::common::bin_daemon::BinDaemon;
use crate::common::sim_daemon::is_last;
use crate::common::{fails, ok};

/// The binary with `system` as the system file and `xdg` as
/// `$XDG_CONFIG_HOME`, whatever this machine has installed.
fn visroad_with(system: &Path, xdg: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_visroad"))
        .env(layers::SYSTEM_CONFIG_ENV, system)
        .env("XDG_CONFIG_HOME", xdg)
        .args(args)
        .output()
        .expect("run visroad")
}

#[test]
fn config_show_lays_a_partial_file_over_the_embedded_default() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("lab.toml");
    std::fs::write(&file, "[serial]\nport = \"/dev/ttyUSB7\"\n").unwrap();
    let none = tmp.path().join("absent");
    let out = ok(&visroad_with(
        &none,
        &none,
        &["--config", file.to_str().unwrap(), "config", "show"],
    ));
    let first = out.lines().next().unwrap();
    assert!(
        first.starts_with("# effective configuration: <embedded"),
        "{first}"
    );
    assert!(
        first.ends_with(&format!(", then {}", file.display())),
        "{first}"
    );
    assert!(out.contains("port = \"/dev/ttyUSB7\""), "{out}");
    // Everything else is still there: the output is a complete config.
    let body: String = out.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let cfg = visroad::config::Config::from_toml(&body, ConfigSource::Embedded).unwrap();
    assert_eq!(cfg.serial.port, "/dev/ttyUSB7");
    assert_eq!(cfg.cameras.len(), 2);
}

#[test]
fn without_config_the_system_then_the_user_file_apply() {
    let tmp = tempfile::tempdir().unwrap();
    let system = tmp.path().join("system.toml");
    std::fs::write(
        &system,
        "[daemon]\nipc_prefix = \"sys_\"\ndivergence_deg = 4.5\n",
    )
    .unwrap();
    let xdg = tmp.path().join("xdg");
    std::fs::create_dir_all(xdg.join("visroad")).unwrap();
    let user = xdg.join("visroad/visroad.toml");
    std::fs::write(&user, "[daemon]\nipc_prefix = \"me_\"\n").unwrap();
    let files = ok(&visroad_with(&system, &xdg, &["config", "files"]));
    assert_eq!(files, format!("{}\n{}\n", system.display(), user.display()));
    let shown = ok(&visroad_with(&system, &xdg, &["config", "show"]));
    assert!(shown.contains("ipc_prefix = \"me_\""), "{shown}");
    assert!(shown.contains("divergence_deg = 4.5"), "{shown}");
    // --config takes the place of both.
    let none = tmp.path().join("absent");
    let only = ok(&visroad_with(&none, &none, &["config", "files"]));
    assert_eq!(only, "");
}

#[test]
fn an_unknown_key_in_a_partial_file_names_its_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("lab.toml");
    std::fs::write(
        &file,
        "[serial]\nport = \"/dev/ttyUSB7\"\nbaudrate = 9600\n",
    )
    .unwrap();
    let none = tmp.path().join("absent");
    let err = fails(&visroad_with(
        &none,
        &none,
        &["--config", file.to_str().unwrap(), "config", "show"],
    ));
    let want = format!("{}:3: key `serial.baudrate`: unknown field", file.display());
    assert!(err.contains(&want), "{err}");
}

#[test]
fn a_daemon_runs_on_a_three_key_file_and_reaches_a_goal() {
    let d = BinDaemon::start("partial");
    let client = IpcClient::connect(&d.cfg.daemon.ipc_prefix).unwrap();
    let mut goal = d.start_deg();
    goal[0] += 4.0;
    let stream = client
        .send_goal(joint_goal(1, &goal), &[])
        .unwrap()
        .expect("the daemon answers");
    let deadline = Instant::now() + Duration::from_secs(60);
    let last: GoalResponse = loop {
        assert!(Instant::now() < deadline, "no final answer within 60 s");
        if let Some(r) = stream.next(Duration::from_millis(200)).unwrap()
            && is_last(&r)
        {
            break r;
        }
    };
    let status = d.stop();
    assert_eq!(
        GoalEvent::try_from(last.event),
        Ok(GoalEvent::Done),
        "{last:?}"
    );
    assert!(status.success(), "the daemon exited {status}");
}
