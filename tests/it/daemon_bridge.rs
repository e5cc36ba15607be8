//! `visroad bridge` against `daemon --sim`: a client of the socket sends a
//! joint goal and follows it to `Done`, asks for the status, halts, and a
//! bad line gets an error while the connection stays; the socket is 0660
//! in the operators' group, so another user gets in only as a member.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::fs::PermissionsExt as _;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use visroad::daemon::bridge::{BridgeSettings, serve};

use crate::common::sim_daemon::{SimDaemon, unseen_configuration};

/// Debian's interpreter: one in root's home (pyenv) is not the other user's to run.
const PYTHON: &str = "/usr/bin/python3";

/// The socket's group in the test, one no account is in.
const OPERATORS: u32 = 65533;

fn root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// A status request on `socket` as uid 65534, in the operators' group
/// (`member`) or in no group at all.
fn as_uid_65534(socket: &Path, member: bool) -> std::process::Output {
    let groups = if member {
        format!("--groups={OPERATORS}")
    } else {
        "--clear-groups".to_string()
    };
    let client = "import socket, sys\n\
s = socket.socket(socket.AF_UNIX)\n\
s.connect(sys.argv[1])\n\
s.sendall(b'{\"op\":\"status\"}\\n')\n\
print(s.makefile().readline())\n";
    std::process::Command::new("timeout")
        .args(["30", "setpriv", "--reuid=65534", "--regid=65534", &groups])
        .args([PYTHON, "-c", client])
        .arg(socket)
        .output()
        .expect("run setpriv")
}

fn line(r: &mut impl BufRead) -> serde_json::Value {
    let mut s = String::new();
    r.read_line(&mut s).unwrap();
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("{e}: {s:?}"))
}

#[test]
fn a_socket_client_reaches_a_goal_reads_the_status_and_halts() {
    let d = SimDaemon::start("bridge", &[]);
    let tmp = tempfile::tempdir().unwrap();
    // The other user must reach the socket through its folder.
    std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    let socket = tmp.path().join("bridge.sock");
    let settings = BridgeSettings {
        socket: socket.clone(),
        // A group of its own: as root the test may give the socket any gid.
        group: root().then_some(OPERATORS),
        prefix: d.cfg.daemon.ipc_prefix.clone(),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let bridge = std::thread::spawn(move || serve(&settings, &s));
    let t0 = Instant::now();
    while !socket.exists() {
        assert!(t0.elapsed() < Duration::from_secs(10), "no socket");
        std::thread::sleep(Duration::from_millis(10));
    }
    let mode = std::fs::metadata(&socket).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o660);
    let stream = UnixStream::connect(&socket).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let mut out = &stream;
    let mut reader = BufReader::new(&stream);

    writeln!(out, "not json").unwrap();
    let e = line(&mut reader);
    assert!(
        e["error"].as_str().unwrap().contains("not understood"),
        "{e}"
    );

    let goal = unseen_configuration(&d.cfg, 21);
    writeln!(
        out,
        "{}",
        serde_json::json!({"op": "goal", "joints": goal, "id": 77})
    )
    .unwrap();
    let mut events = Vec::new();
    loop {
        let r = line(&mut reader);
        assert_eq!(r["request_id"], 77, "{r}");
        let ev = r["event"].as_str().unwrap().to_string();
        events.push(ev.clone());
        if matches!(ev.as_str(), "Done" | "Rejected" | "Aborted") {
            break;
        }
    }
    assert_eq!(
        events.first().map(String::as_str),
        Some("Accepted"),
        "{events:?}"
    );
    assert_eq!(
        events.last().map(String::as_str),
        Some("Done"),
        "{events:?}"
    );

    writeln!(out, r#"{{"op":"status"}}"#).unwrap();
    let st = line(&mut reader);
    assert_eq!(st["cameras"], "Streaming", "{st}");

    writeln!(out, r#"{{"op":"halt"}}"#).unwrap();
    let h = line(&mut reader);
    assert_eq!(h["halted"], true, "{h}");

    if !Path::new(PYTHON).exists() {
        eprintln!("the second-user part skipped: no {PYTHON} for its client");
    } else if root() {
        let (member, outsider) = (as_uid_65534(&socket, true), as_uid_65534(&socket, false));
        assert!(
            member.status.success()
                && String::from_utf8_lossy(&member.stdout).contains("Streaming"),
            "a member of the group: {member:?}"
        );
        assert!(
            !outsider.status.success()
                && String::from_utf8_lossy(&outsider.stderr).contains("PermissionError"),
            "a user outside the group: {outsider:?}"
        );
    } else {
        eprintln!("the second-user part skipped: switching uid needs root");
    }

    drop(reader);
    drop(stream);
    stop.store(true, Ordering::SeqCst);
    bridge.join().unwrap().unwrap();
    assert!(!socket.exists(), "the socket is removed at the end");
}
