//! The systemd files as installed: `make install DESTDIR=… BIN=<this build's
//! binary>` lays out a tree that `systemd-analyze verify --root` accepts
//! without a single complaint, and whose sysusers.d/tmpfiles.d files create
//! the account and the directories the unit relies on.
//!
//! systemd-analyze must be installed (`make deps` does it): these tests fail
//! rather than skip without it, because a unit nobody verifies rots unseen.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const UNIT: &str = "usr/lib/systemd/system/visroad.service";

/// The host's unit directory: the installed unit is verified against the
/// real `sysinit.target`, `modprobe@.service`, … it depends on, which
/// `--root` otherwise looks for inside the (empty) tree.
const HOST_UNITS: &[&str] = &["/usr/lib/systemd/system", "/lib/systemd/system"];

fn tool(name: &str) -> PathBuf {
    for dir in ["/usr/bin", "/bin", "/usr/sbin", "/sbin"] {
        let p = Path::new(dir).join(name);
        if p.is_file() {
            return p;
        }
    }
    panic!("{name} not found: install systemd (`make deps`, or `apt-get install systemd`)");
}

fn run(cmd: &mut Command) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    if !out.status.success() {
        panic!(
            "{cmd:?} failed ({}):\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

/// A fresh root holding the host's units and then `make install`'s files.
fn installed_tree() -> tempfile::TempDir {
    let root = tempfile::tempdir().unwrap();
    let units = root.path().join("usr/lib/systemd/system");
    std::fs::create_dir_all(&units).unwrap();
    let host = HOST_UNITS
        .iter()
        .find(|d| Path::new(d).join("sysinit.target").exists())
        .unwrap_or_else(|| panic!("no systemd units under {HOST_UNITS:?}: install systemd"));
    run(Command::new("cp")
        .arg("-a")
        .arg(format!("{host}/."))
        .arg(&units));
    run(Command::new("make")
        .arg("-C")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .arg("--no-print-directory")
        .arg("install")
        .arg(format!("DESTDIR={}", root.path().display()))
        .arg(format!("BIN={}", env!("CARGO_BIN_EXE_visroad")))
        // Under `make test` the outer make's jobserver is not ours to use.
        .env_remove("MAKEFLAGS")
        .env_remove("MFLAGS")
        .env_remove("MAKELEVEL"));
    root
}

/// `systemd-analyze verify`'s stderr for the unit at `unit` (inside `root`).
fn verify(root: &Path, unit: &Path) -> (bool, String) {
    let out = Command::new(tool("systemd-analyze"))
        .arg("verify")
        .arg(format!("--root={}", root.display()))
        .arg(unit)
        .output()
        .expect("run systemd-analyze");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn make_install_lays_out_the_tree() {
    let root = installed_tree();
    for f in [
        "usr/bin/visroad",
        UNIT,
        "usr/lib/tmpfiles.d/visroad.conf",
        "usr/lib/sysusers.d/visroad.conf",
        "etc/visroad/visroad.toml",
    ] {
        assert!(
            root.path().join(f).is_file(),
            "make install did not write {f}"
        );
    }
    let config_path = root.path().join("etc/visroad/visroad.toml");
    let config = std::fs::read_to_string(&config_path).unwrap();
    let template = include_str!("../../calibration/lab-template.toml");
    assert_eq!(config, template);
    visroad::config::Config::load(Some(&config_path)).expect("the installed config loads");
}

/// The unit's ExecStart= is a command line the installed binary accepts.
#[test]
fn exec_start_parses() {
    let root = installed_tree();
    let unit = std::fs::read_to_string(root.path().join(UNIT)).unwrap();
    let exec = unit
        .lines()
        .find_map(|l| l.strip_prefix("ExecStart="))
        .expect("an ExecStart= line");
    let mut words = exec.split_whitespace();
    assert_eq!(words.next(), Some("/usr/bin/visroad"));
    let config = root.path().join("etc/visroad/visroad.toml");
    let args: Vec<String> = words
        .map(|w| match w {
            "/etc/visroad/visroad.toml" => config.display().to_string(),
            w => w.to_string(),
        })
        .collect();
    run(Command::new(root.path().join("usr/bin/visroad"))
        .args(&args)
        .arg("--help"));
}

#[test]
fn installed_unit_verifies_without_warnings() {
    let root = installed_tree();
    let (ok, stderr) = verify(root.path(), &root.path().join(UNIT));
    assert!(ok, "systemd-analyze verify failed:\n{stderr}");
    assert!(
        stderr.trim().is_empty(),
        "systemd-analyze verify warned:\n{stderr}"
    );
}

/// The check above is only worth something if verify speaks up: it exits 0
/// on an unknown directive or a bad value, and only warns.
#[test]
fn verify_flags_a_broken_unit() {
    let root = installed_tree();
    let good = std::fs::read_to_string(root.path().join(UNIT)).unwrap();
    let broken_path = root
        .path()
        .join("usr/lib/systemd/system/visroad-broken.service");
    for (from, to) in [
        ("ProtectSystem=strict", "ProtectSytem=strict"),
        (
            "DeviceAllow=char-video4linux rw",
            "DeviceAllow=char-video4linux rwx",
        ),
        ("WatchdogSec=10s", "WatchdogSec=ten"),
        (
            "ExecStart=/usr/bin/visroad ",
            "ExecStart=/usr/bin/visroad-missing ",
        ),
    ] {
        assert!(good.contains(from), "the unit no longer has {from:?}");
        std::fs::write(&broken_path, good.replace(from, to)).unwrap();
        let (ok, stderr) = verify(root.path(), &broken_path);
        assert!(
            !ok || !stderr.trim().is_empty(),
            "verify passed {to:?} silently"
        );
    }
}

#[test]
fn sysusers_and_tmpfiles_create_what_the_unit_needs() {
    let root = installed_tree();
    run(Command::new(tool("systemd-sysusers")).arg(format!("--root={}", root.path().display())));
    let passwd = std::fs::read_to_string(root.path().join("etc/passwd")).unwrap();
    let user: Vec<&str> = passwd
        .lines()
        .find(|l| l.starts_with("visroad:"))
        .unwrap_or_else(|| panic!("no visroad user in\n{passwd}"))
        .split(':')
        .collect();
    assert_eq!(user[5], "/var/lib/visroad", "home: {user:?}");
    let group = std::fs::read_to_string(root.path().join("etc/group")).unwrap();
    for g in ["video", "dialout"] {
        let line = group
            .lines()
            .find(|l| l.starts_with(&format!("{g}:")))
            .unwrap_or_else(|| panic!("no {g} group in\n{group}"));
        assert!(
            line.rsplit(':')
                .next()
                .unwrap()
                .split(',')
                .any(|m| m == "visroad"),
            "visroad not in {line}"
        );
    }

    // Changing ownership to the new account needs root (as on CI).
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("not root: tmpfiles ownership not checked");
        return;
    }
    run(Command::new(tool("systemd-tmpfiles"))
        .arg(format!("--root={}", root.path().display()))
        .arg("--create")
        .arg("visroad.conf"));
    use std::os::unix::fs::MetadataExt;
    let uid: u32 = user[2].parse().unwrap();
    for dir in ["tmp/iceoryx2", "var/lib/visroad"] {
        let meta = std::fs::metadata(root.path().join(dir))
            .unwrap_or_else(|e| panic!("tmpfiles did not create /{dir}: {e}"));
        assert!(meta.is_dir());
        assert_eq!(meta.uid(), uid, "/{dir} not owned by visroad");
        assert_eq!(meta.mode() & 0o7777, 0o750, "/{dir} mode");
    }
}

/// `systemd-analyze security`'s rating of the installed unit, the figure
/// issue 23 bounds by 2.0 ("OK" below 5.0 is not enough for a daemon that
/// moves an arm). Each exception the rating still counts is explained in
/// systemd/README.md.
#[test]
fn installed_unit_is_rated_at_most_2_0_by_systemd_analyze_security() {
    let root = installed_tree();
    let score = exposure(root.path());
    assert!(score <= 2.0, "exposure {score} > 2.0");
}

/// `systemd-analyze security`'s overall exposure of the unit in `root`.
fn exposure(root: &Path) -> f64 {
    let out = run(Command::new(tool("systemd-analyze"))
        .arg("security")
        .arg("--offline=yes")
        .arg(format!("--root={}", root.display()))
        .arg("--no-pager")
        .arg("visroad.service"));
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    text.lines()
        .find_map(|l| l.split_once("Overall exposure level for visroad.service:"))
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no overall exposure level in:\n{text}"))
}

/// `unit`'s drop-in `name`, installed beside the docs, put in place: it
/// verifies cleanly; the unit's rating with it.
fn rating_with_drop_in(name: &str) -> f64 {
    let root = installed_tree();
    let doc = root.path().join("usr/share/doc/visroad").join(name);
    let dir = root.path().join("etc/systemd/system/visroad.service.d");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&doc, dir.join(name))
        .unwrap_or_else(|e| panic!("make install puts {name} in the docs: {e}"));
    let (ok, stderr) = verify(root.path(), &root.path().join(UNIT));
    assert!(
        ok && stderr.trim().is_empty(),
        "systemd-analyze verify with {name}:\n{stderr}"
    );
    let score = exposure(root.path());
    eprintln!("exposure with {name}: {score}");
    score
}

/// The live view's drop-in (systemd/live-view.conf) opens loopback TCP
/// only: the rating it costs (0.9 to 1.6 when measured) stays within the
/// unit's own bound.
#[test]
fn the_live_view_drop_in_verifies_and_keeps_the_rating_at_most_2_0() {
    let score = rating_with_drop_in("live-view.conf");
    assert!(score <= 2.0, "exposure {score} > 2.0");
}

/// The ROS 2 bridge's drop-in (systemd/ros2.conf) opens the host's network
/// to UDP, the one thing DDS needs (1.8 when measured).
#[test]
fn the_ros2_drop_in_verifies_and_keeps_the_rating_at_most_2_0() {
    let score = rating_with_drop_in("ros2.conf");
    assert!(score <= 2.0, "exposure {score} > 2.0");
}
