//! The systemd side of `Type=notify` (`sd_notify(3)`): `READY=1`, `STATUS=`,
//! `WATCHDOG=1` and `STOPPING=1` datagrams to `$NOTIFY_SOCKET`.
//!
//! Written on std's `UnixDatagram` rather than the `sd-notify` crate because
//! tests need a notifier aimed at a socket of their own ([`Notifier::to_socket`])
//! without touching the process environment, which is `unsafe` to change once
//! threads run. Both path sockets and Linux abstract sockets (`@name`) work.
//! Outside systemd every call is a no-op, and a failed send is logged once and
//! never stops the daemon: losing the watchdog is systemd's business to act on.

use std::ffi::OsString;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Where the notifications go.
#[derive(Debug)]
enum Target {
    Path(PathBuf),
    /// Linux abstract namespace: `$NOTIFY_SOCKET` of `@name` (the `@` stands for a NUL byte).
    Abstract(Vec<u8>),
}

/// Sends service-state notifications to systemd; see the module docs.
#[derive(Debug)]
pub struct Notifier {
    /// The socket and its address, or `None` for the no-op notifier.
    sink: Option<(UnixDatagram, Target)>,
    /// The watchdog timeout systemd enforces (`WatchdogSec=` / `$WATCHDOG_USEC`).
    watchdog: Option<Duration>,
    /// Set after the first failed send, so a dead socket is not logged per heartbeat.
    warned: AtomicBool,
}

impl Notifier {
    /// From $NOTIFY_SOCKET / $WATCHDOG_USEC / $WATCHDOG_PID; a no-op notifier when unset.
    ///
    /// The variables stay set (unsetting them is `unsafe` with threads running);
    /// child processes inherit them, and `NotifyAccess=main` makes systemd
    /// ignore anything they send.
    pub fn from_env() -> Self {
        Self::from_vars(
            std::env::var_os("NOTIFY_SOCKET"),
            std::env::var_os("WATCHDOG_USEC"),
            std::env::var_os("WATCHDOG_PID"),
            std::process::id(),
        )
    }

    /// For tests: notify to this socket path, with this watchdog timeout (what
    /// `WatchdogSec=` would be: [`Self::watchdog_interval`] is half of it, as
    /// under systemd).
    pub fn to_socket(path: &Path, watchdog: Option<Duration>) -> Self {
        Self::new(Some(Target::Path(path.to_path_buf())), watchdog)
    }

    /// READY=1 + STATUS=: start-up is complete.
    pub fn ready(&self, status: &str) {
        self.send(&format!("READY=1\nSTATUS={}", one_line(status)));
    }

    /// STATUS=: free-form text shown by `systemctl status`.
    pub fn status(&self, text: &str) {
        self.send(&format!("STATUS={}", one_line(text)));
    }

    /// WATCHDOG=1: the service is alive; systemd restarts it when these stop.
    pub fn watchdog(&self) {
        self.send("WATCHDOG=1");
    }

    /// STOPPING=1 + STATUS=: shutdown has begun.
    pub fn stopping(&self, status: &str) {
        self.send(&format!("STOPPING=1\nSTATUS={}", one_line(status)));
    }

    /// How often to send WATCHDOG=1: half of WATCHDOG_USEC, None when no watchdog is set.
    pub fn watchdog_interval(&self) -> Option<Duration> {
        self.watchdog.map(|t| t / 2)
    }

    /// Whether notifications go anywhere (false outside systemd).
    pub fn enabled(&self) -> bool {
        self.sink.is_some()
    }

    /// The environment's meaning per `sd_notify(3)` and `sd_watchdog_enabled(3)`,
    /// with the variables passed in so tests need not set them.
    fn from_vars(
        notify_socket: Option<OsString>,
        watchdog_usec: Option<OsString>,
        watchdog_pid: Option<OsString>,
        pid: u32,
    ) -> Self {
        let target = notify_socket.and_then(|s| parse_target(s.as_bytes()));
        Self::new(target, parse_watchdog(watchdog_usec, watchdog_pid, pid))
    }

    fn new(target: Option<Target>, watchdog: Option<Duration>) -> Self {
        let sink = target.and_then(|t| match UnixDatagram::unbound() {
            Ok(sock) => Some((sock, t)),
            Err(e) => {
                tracing::warn!("systemd notifications disabled: cannot create a socket: {e}");
                None
            }
        });
        Self {
            sink,
            watchdog,
            warned: AtomicBool::new(false),
        }
    }

    fn send(&self, message: &str) {
        let Some((sock, target)) = &self.sink else {
            return;
        };
        let sent = match target {
            Target::Path(p) => sock.send_to(message.as_bytes(), p),
            Target::Abstract(name) => {
                abstract_addr(name).and_then(|addr| sock.send_to_addr(message.as_bytes(), &addr))
            }
        };
        if let Err(e) = sent {
            if self.warned.swap(true, Ordering::Relaxed) {
                tracing::debug!("systemd notification to {target:?} failed: {e}");
            } else {
                tracing::warn!(
                    "systemd notification to {target:?} failed: {e} (further failures are logged at debug level)"
                );
            }
        }
    }
}

/// `$NOTIFY_SOCKET`: an absolute path or `@abstract-name`; anything else
/// (empty, relative, or newer systemd's `vsock:`) is not for us.
fn parse_target(raw: &[u8]) -> Option<Target> {
    match raw {
        [b'@', name @ ..] if !name.is_empty() => Some(Target::Abstract(name.to_vec())),
        [b'/', ..] => Some(Target::Path(PathBuf::from(std::ffi::OsStr::from_bytes(
            raw,
        )))),
        [] => None,
        _ => {
            tracing::warn!(
                "NOTIFY_SOCKET={:?} is neither an absolute path nor @abstract: not notifying systemd",
                String::from_utf8_lossy(raw)
            );
            None
        }
    }
}

/// `$WATCHDOG_USEC` in microseconds, honoured only when `$WATCHDOG_PID` is
/// unset or names this process (it may have been inherited from a parent).
fn parse_watchdog(
    usec: Option<OsString>,
    watchdog_pid: Option<OsString>,
    pid: u32,
) -> Option<Duration> {
    if let Some(p) = watchdog_pid
        && p.to_str().and_then(|s| s.parse::<u32>().ok()) != Some(pid)
    {
        return None;
    }
    let usec = usec?;
    match usec.to_str().and_then(|s| s.parse::<u64>().ok()) {
        Some(n) if n > 0 => Some(Duration::from_micros(n)),
        _ => {
            tracing::warn!("WATCHDOG_USEC={usec:?} is not a positive integer: watchdog off");
            None
        }
    }
}

#[cfg(target_os = "linux")]
fn abstract_addr(name: &[u8]) -> std::io::Result<SocketAddr> {
    use std::os::linux::net::SocketAddrExt;
    SocketAddr::from_abstract_name(name)
}

#[cfg(not(target_os = "linux"))]
fn abstract_addr(_name: &[u8]) -> std::io::Result<SocketAddr> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "abstract sockets exist only on Linux",
    ))
}

/// A newline would start a new `KEY=` assignment: a status text (often an
/// error message) must not be able to inject `READY=1` or anything else.
fn one_line(text: &str) -> String {
    text.replace(['\n', '\r'], " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bound receiver in a fresh directory, with a short timeout so a
    /// missing message fails the test instead of hanging it.
    fn receiver() -> (tempfile::TempDir, PathBuf, UnixDatagram) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notify.sock");
        let sock = UnixDatagram::bind(&path).unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        (dir, path, sock)
    }

    fn recv(sock: &UnixDatagram) -> String {
        let mut buf = [0u8; 4096];
        let n = sock.recv(&mut buf).expect("a notification datagram");
        String::from_utf8(buf[..n].to_vec()).unwrap()
    }

    fn os(s: &str) -> Option<OsString> {
        Some(OsString::from(s))
    }

    #[test]
    fn each_call_sends_its_datagram() {
        let (_dir, path, sock) = receiver();
        let n = Notifier::to_socket(&path, None);
        assert!(n.enabled());
        n.ready("model loaded, cameras streaming");
        assert_eq!(
            recv(&sock),
            "READY=1\nSTATUS=model loaded, cameras streaming"
        );
        n.status("moving: waypoint 3 of 7");
        assert_eq!(recv(&sock), "STATUS=moving: waypoint 3 of 7");
        n.watchdog();
        assert_eq!(recv(&sock), "WATCHDOG=1");
        n.stopping("halting the arm");
        assert_eq!(recv(&sock), "STOPPING=1\nSTATUS=halting the arm");
    }

    #[test]
    fn status_text_cannot_inject_assignments() {
        let (_dir, path, sock) = receiver();
        let n = Notifier::to_socket(&path, None);
        n.status("driver fault\nREADY=1\r\nWATCHDOG=1");
        let msg = recv(&sock);
        assert_eq!(msg.lines().count(), 1, "{msg:?}");
        assert!(msg.starts_with("STATUS=driver fault "), "{msg:?}");
    }

    #[test]
    fn watchdog_interval_is_half_the_timeout() {
        let (_dir, path, _sock) = receiver();
        let n = Notifier::to_socket(&path, Some(Duration::from_secs(10)));
        assert_eq!(n.watchdog_interval(), Some(Duration::from_secs(5)));
        assert_eq!(Notifier::to_socket(&path, None).watchdog_interval(), None);
    }

    #[test]
    fn environment_without_socket_is_a_no_op() {
        let n = Notifier::from_vars(None, None, None, 42);
        assert!(!n.enabled());
        assert_eq!(n.watchdog_interval(), None);
        n.ready("x");
        n.watchdog();
        n.stopping("x");
        for relative in ["", "notify.sock", "vsock:2:1234", "@"] {
            assert!(
                !Notifier::from_vars(os(relative), None, None, 42).enabled(),
                "{relative:?}"
            );
        }
    }

    #[test]
    fn environment_path_socket_and_watchdog() {
        let (_dir, path, sock) = receiver();
        let n = Notifier::from_vars(
            Some(path.clone().into_os_string()),
            os("3000000"),
            os("42"),
            42,
        );
        assert_eq!(n.watchdog_interval(), Some(Duration::from_millis(1500)));
        n.watchdog();
        assert_eq!(recv(&sock), "WATCHDOG=1");
    }

    #[test]
    fn watchdog_for_another_pid_or_garbage_is_off() {
        let pid_other = Notifier::from_vars(None, os("3000000"), os("41"), 42);
        assert_eq!(pid_other.watchdog_interval(), None);
        let no_pid = Notifier::from_vars(None, os("3000000"), None, 42);
        assert_eq!(
            no_pid.watchdog_interval(),
            Some(Duration::from_millis(1500))
        );
        for bad in ["", "0", "-5", "5s", "1e6"] {
            let n = Notifier::from_vars(None, os(bad), None, 42);
            assert_eq!(n.watchdog_interval(), None, "{bad:?}");
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn abstract_socket_receives() {
        use std::os::linux::net::SocketAddrExt;
        let name = format!("visroad-notify-test-{}", std::process::id());
        let addr = SocketAddr::from_abstract_name(name.as_bytes()).unwrap();
        let sock = UnixDatagram::bind_addr(&addr).unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let n = Notifier::from_vars(os(&format!("@{name}")), None, None, 42);
        n.ready("up");
        assert_eq!(recv(&sock), "READY=1\nSTATUS=up");
    }

    #[test]
    fn dead_socket_warns_once_and_carries_on() {
        let dir = tempfile::tempdir().unwrap();
        let n = Notifier::to_socket(&dir.path().join("nobody-listens"), None);
        assert!(!n.warned.load(Ordering::Relaxed));
        n.watchdog();
        assert!(n.warned.load(Ordering::Relaxed));
        n.watchdog();
        n.stopping("still no listener");
    }
}
