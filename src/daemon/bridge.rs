//! `visroad bridge`: the daemon's goals and halts for users other than its
//! own. iceoryx2 0.10 lets only one user into a domain, so a program of
//! another user cannot be an IPC client. The bridge runs as the daemon's
//! user and listens on a Unix socket whose group decides who may use it
//! (mode 0660): a group of operators, not every local user. Each line a
//! client sends is one JSON request; the bridge answers in JSON lines:
//!
//! - `{"op":"goal","joints":[A,B,C]}` (learned joints, degrees; optional
//!   `"id"`): every response of the goal, as `daemon --record` writes them
//!   on `/goal` ([`super::session::goal`]), until the last;
//! - `{"op":"halt"}`: `{"op":"halt","halted":true,"aborted_goal":false}`;
//! - `{"op":"status"}`: the daemon's status as on `/status`.
//!
//! A request the bridge cannot read gets `{"error":"…"}` and the connection
//! stays. Every connection is logged with the peer's uid and pid.

use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::fs::PermissionsExt as _;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context as _;
use serde::Deserialize;
use serde_json::{Value, json};
use visroad_ipc::{GoalEvent, GoalResponse};

use super::client::{IpcClient, fresh_request_id, joint_goal};
use super::session;

/// How long a halt may take to be answered.
const HALT_WAIT: Duration = Duration::from_secs(5);
/// A goal's stream is given up when the daemon says nothing for this long.
const SILENCE: Duration = Duration::from_secs(10);
/// How often the accepting loop looks for a stop.
const POLL: Duration = Duration::from_millis(50);
/// The longest request line read.
const MAX_LINE: usize = 64 * 1024;

/// What a client may ask.
#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "lowercase", deny_unknown_fields)]
enum Request {
    Goal { joints: Vec<f64>, id: Option<u64> },
    Halt,
    Status,
}

/// Where the bridge listens and whom it serves.
#[derive(Debug, Clone)]
pub struct BridgeSettings {
    pub socket: PathBuf,
    /// The socket's group (its members may connect); `None`: the bridge's own.
    pub group: Option<u32>,
    /// The daemon's IPC domain.
    pub prefix: String,
}

/// The group id of `name`.
pub fn group_id(name: &str) -> anyhow::Result<u32> {
    let c = std::ffi::CString::new(name).context("a group name has no NUL byte")?;
    // SAFETY: getgrnam reads a NUL-terminated string and returns a pointer
    // into static storage or null; the gid is copied out at once.
    let g = unsafe { libc::getgrnam(c.as_ptr()) };
    if g.is_null() {
        anyhow::bail!(
            "no group `{name}` on this machine (create it with groupadd, or leave --group out)"
        );
    }
    // SAFETY: checked non-null above.
    Ok(unsafe { (*g).gr_gid })
}

/// Serves until `stop` is set: binds the socket (replacing a stale one),
/// gives it to the group with mode 0660, and answers each connection on a
/// thread of its own.
pub fn serve(settings: &BridgeSettings, stop: &AtomicBool) -> anyhow::Result<()> {
    let path = &settings.socket;
    if path.exists() {
        // Only a socket is replaced: a file of another kind is the user's.
        let meta = std::fs::symlink_metadata(path)?;
        use std::os::unix::fs::FileTypeExt as _;
        if !meta.file_type().is_socket() {
            anyhow::bail!(
                "{} exists and is not a socket: choose another --socket",
                path.display()
            );
        }
        std::fs::remove_file(path)
            .with_context(|| format!("removing the stale socket {}", path.display()))?;
    }
    let listener =
        UnixListener::bind(path).with_context(|| format!("listening on {}", path.display()))?;
    let _cleanup = RemoveOnDrop(path.clone());
    restrict(path, settings.group)?;
    listener.set_nonblocking(true)?;
    tracing::info!(socket = %path.display(), "bridge listening");
    let mut threads: Vec<JoinHandle<()>> = Vec::new();
    let stop_all = Arc::new(AtomicBool::new(false));
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                let prefix = settings.prefix.clone();
                let s = stop_all.clone();
                threads.push(
                    std::thread::Builder::new()
                        .name("bridge-client".into())
                        .spawn(move || connection(stream, &prefix, &s))?,
                );
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::thread::sleep(POLL),
            Err(e) => return Err(e).context("accepting a bridge client"),
        }
        threads.retain(|t| !t.is_finished());
    }
    stop_all.store(true, Ordering::SeqCst);
    for t in threads {
        let _ = t.join();
    }
    Ok(())
}

struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Mode 0660 and the operators' group on the socket.
fn restrict(path: &Path, group: Option<u32>) -> anyhow::Result<()> {
    if let Some(gid) = group {
        std::os::unix::fs::chown(path, None, Some(gid)).with_context(|| {
            format!(
                "giving {} to group {gid} (the bridge's user must be a member)",
                path.display()
            )
        })?;
    }
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o660))
        .with_context(|| format!("setting the mode of {}", path.display()))
}

/// The peer's uid and pid (`SO_PEERCRED`), for the log.
fn peer(stream: &UnixStream) -> Option<(u32, i32)> {
    use std::os::fd::AsRawFd as _;
    let mut cred = libc::ucred {
        pid: 0,
        uid: 0,
        gid: 0,
    };
    let mut len = std::mem::size_of::<libc::ucred>() as libc::socklen_t;
    // SAFETY: the buffer and its length describe `cred`, which outlives the call.
    let rc = unsafe {
        libc::getsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_PEERCRED,
            (&mut cred as *mut libc::ucred).cast(),
            &mut len,
        )
    };
    (rc == 0).then_some((cred.uid, cred.pid))
}

fn connection(stream: UnixStream, prefix: &str, stop: &AtomicBool) {
    let who = peer(&stream);
    tracing::info!(uid = ?who.map(|w| w.0), pid = ?who.map(|w| w.1), "bridge client connected");
    let client = match IpcClient::connect(prefix) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(
                &stream,
                "{}",
                json!({ "error": format!("no daemon in IPC domain `{prefix}`: {e}") })
            );
            return;
        }
    };
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let mut out = &stream;
    let mut reader = BufReader::new(&stream);
    let mut line = String::new();
    while !stop.load(Ordering::Relaxed) {
        line.clear();
        match Read::by_ref(&mut reader)
            .take(MAX_LINE as u64)
            .read_line(&mut line)
        {
            Ok(0) => break,
            Ok(_) if !line.ends_with('\n') && line.len() >= MAX_LINE => {
                let _ = writeln!(
                    out,
                    "{}",
                    json!({ "error": format!("a request is one line of at most {MAX_LINE} bytes") })
                );
                break;
            }
            Ok(_) => {
                for reply in answer(&client, line.trim()) {
                    if writeln!(out, "{reply}").is_err() {
                        return;
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => break,
        }
    }
    let _ = out.flush();
}

/// Whether `r` ends its goal's stream.
fn is_last(r: &GoalResponse) -> bool {
    matches!(
        GoalEvent::try_from(r.event),
        Ok(GoalEvent::Rejected | GoalEvent::Done | GoalEvent::Aborted)
    )
}

/// The reply lines to one request line.
fn answer(client: &IpcClient, line: &str) -> Vec<Value> {
    if line.is_empty() {
        return Vec::new();
    }
    let request: Request = match serde_json::from_str(line) {
        Ok(r) => r,
        Err(e) => {
            return vec![json!({ "error": format!(
                "request not understood ({e}); expected {{\"op\":\"goal\",\"joints\":[..]}}, {{\"op\":\"halt\"}} or {{\"op\":\"status\"}}"
            ) })];
        }
    };
    let failed = |e: &dyn std::fmt::Display| vec![json!({ "error": e.to_string() })];
    match request {
        Request::Goal { joints, id } => {
            let id = id.unwrap_or_else(fresh_request_id);
            let stream = match client.send_goal(joint_goal(id, &joints), &[]) {
                Ok(Some(s)) => s,
                Ok(None) => return failed(&"no daemon serves goals in this IPC domain"),
                Err(e) => return failed(&e),
            };
            let mut watch = match client.watch(stream, SILENCE) {
                Ok(w) => w,
                Err(e) => return failed(&e),
            };
            let mut out = Vec::new();
            loop {
                match watch.next_response() {
                    Ok(r) => {
                        out.push(session::goal(&r));
                        if is_last(&r) {
                            return out;
                        }
                    }
                    Err(e) => {
                        out.push(json!({ "error": e.to_string() }));
                        return out;
                    }
                }
            }
        }
        Request::Halt => match client.halt(fresh_request_id(), HALT_WAIT) {
            Ok(Some(r)) => vec![
                json!({ "op": "halt", "halted": r.halted == 1, "aborted_goal": r.aborted_goal == 1 }),
            ],
            Ok(None) => failed(&"no daemon answered the halt"),
            Err(e) => failed(&e),
        },
        Request::Status => {
            let latest = client.status().map_err(|e| e.to_string()).and_then(|sub| {
                super::client::poll_until(Duration::from_secs(2), || {
                    sub.receive()
                        .map(|s| s.map(|s| *s))
                        .map_err(|e| e.to_string())
                })
            });
            match latest {
                Ok(Some(s)) => vec![session::status(&s)],
                Ok(None) => failed(&"the daemon published no status within 2 s"),
                Err(e) => failed(&e),
            }
        }
    }
}
