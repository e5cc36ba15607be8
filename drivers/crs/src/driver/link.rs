//! One command in flight: drain what the controller printed unasked, send
//! the line, read until its prompt or the deadline, strip and check the
//! echo, surface error lines. Raw byte I/O for the ACI handshake.
//!
//! A command whose reply was not read (a timeout, a halt cutting the wait
//! short) leaves the line out of step: its reply may still come. The next
//! command then resynchronises first (a bare CR, answered by its prompt
//! once every earlier reply is out, since the controller answers in
//! order), and late echoes are recognised as such ([`Stale`]) instead of
//! being taken for a garbled echo. `HALT` alone skips the resync: it goes
//! on the line at once, and late echoes ahead of its own are dropped.

use std::time::{Duration, Instant};

use crate::arm::{Beat, HaltSignal};
use crate::codec::{Command, ErrorLine, RawReply, ReplyParser};
use crate::error::ArmError;
use crate::transport::{Transport, TransportError};

use super::stale::Stale;

/// Ctrl-Z: sends a C500 back to ACI and halts a C500C. Never written.
const CTRL_Z: u8 = 0x1A;
/// Longest single read wait, so deadlines are met closely and a halt is
/// noticed within it.
const READ_SLICE: Duration = Duration::from_millis(10);
/// Most bytes one drain reads, in case the controller floods (`W1`).
const DRAIN_LIMIT: usize = 64 * 1024;

/// The output of one command: its lines after the echo.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    pub lines: Vec<String>,
}

pub struct Link<T> {
    port: Option<T>,
    parser: ReplyParser,
    /// Whether the controller echoes commands, once seen.
    pub echo: Option<bool>,
    unsolicited: Vec<String>,
    /// Commands sent whose replies were not read.
    stale: Stale,
    /// While connecting, a halt request does not cut a bare CR short
    /// (nothing moves yet, and a cut probe would read as a dead line).
    pub connecting: bool,
    /// Interrupts the wait for a motion command's prompt, which may only
    /// come when the motion ends.
    halt: HaltSignal,
    /// Called before every read slice: the owner's proof of life.
    pub beat: Beat,
}

impl<T: Transport> Link<T> {
    pub fn new(port: T, halt: HaltSignal) -> Self {
        Self {
            port: Some(port),
            parser: ReplyParser::new(),
            echo: None,
            unsolicited: Vec::new(),
            stale: Stale::default(),
            connecting: false,
            halt,
            beat: Beat::default(),
        }
    }

    pub fn is_open(&self) -> bool {
        self.port.is_some()
    }

    /// Closes the port (after a silent controller or a dead line).
    pub fn close(&mut self) {
        self.port = None;
    }

    fn port(&mut self) -> Result<&mut T, ArmError> {
        self.port.as_mut().ok_or_else(|| {
            ArmError::Disconnected("the port was closed after an earlier failure".into())
        })
    }

    fn lost(&mut self, e: TransportError) -> ArmError {
        self.close();
        ArmError::Disconnected(e.to_string())
    }

    /// Writes bytes as they are; refuses Ctrl-Z.
    pub fn write_raw(&mut self, bytes: &[u8]) -> Result<(), ArmError> {
        if bytes.contains(&CTRL_Z) {
            return Err(ArmError::Disconnected(
                "refusing to send 0x1A (it would switch the controller back to ACI)".into(),
            ));
        }
        let r = self.port()?.write_all(bytes);
        r.map_err(|e| self.lost(e))
    }

    /// Reads bytes one at a time, bypassing the framer, until `done` holds,
    /// `max` bytes arrived or `timeout` passed.
    pub fn read_raw(
        &mut self,
        timeout: Duration,
        max: usize,
        done: impl Fn(&[u8]) -> bool,
    ) -> Result<Vec<u8>, ArmError> {
        let deadline = Instant::now() + timeout;
        let mut got = Vec::new();
        let mut b = [0u8; 1];
        while got.len() < max && !done(&got) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            self.beat.beat();
            let r = self.port()?.read(&mut b, left.min(READ_SLICE));
            match r {
                Ok(1) => got.push(b[0]),
                Ok(_) => {}
                Err(e) => return Err(self.lost(e)),
            }
        }
        Ok(got)
    }

    /// Reads once (up to `READ_SLICE` or the deadline) into the framer.
    fn fill(&mut self, deadline: Instant) -> Result<(), ArmError> {
        let left = deadline.saturating_duration_since(Instant::now());
        let mut buf = [0u8; 512];
        self.beat.beat();
        let r = self.port()?.read(&mut buf, left.min(READ_SLICE));
        match r {
            Ok(n) => {
                self.parser.push(&buf[..n]);
                Ok(())
            }
            Err(e) => Err(self.lost(e)),
        }
    }

    /// Reads until one prompt has framed or `timeout` passed; discards it.
    pub fn await_prompt(&mut self, timeout: Duration) -> Result<bool, ArmError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(r) = self.parser.next_reply() {
                self.keep_unless_stale(r);
                return Ok(true);
            }
            if Instant::now() >= deadline {
                return Ok(false);
            }
            self.fill(deadline)?;
        }
    }

    /// Reads until nothing has arrived for `quiet`, keeping it as
    /// unsolicited (stale prompts after a resync).
    pub fn settle(&mut self, quiet: Duration) -> Result<(), ArmError> {
        let mut buf = [0u8; 512];
        loop {
            self.beat.beat();
            let r = self.port()?.read(&mut buf, quiet);
            match r {
                Ok(0) => break,
                Ok(n) => self.parser.push(&buf[..n]),
                Err(e) => return Err(self.lost(e)),
            }
        }
        self.drain()
    }

    /// Takes everything already received as unsolicited text.
    pub fn drain(&mut self) -> Result<(), ArmError> {
        let mut buf = [0u8; 512];
        let mut total = 0;
        while total < DRAIN_LIMIT {
            let r = self.port()?.read(&mut buf, Duration::ZERO);
            match r {
                Ok(0) => break,
                Ok(n) => {
                    total += n;
                    self.parser.push(&buf[..n]);
                }
                Err(e) => return Err(self.lost(e)),
            }
        }
        while let Some(r) = self.parser.next_reply() {
            self.keep_unless_stale(r);
        }
        // A late reply may be half in: leave it to be framed whole.
        if self.stale.is_empty() {
            let pending = self.parser.take_pending();
            self.unsolicited.extend(pending);
        }
        Ok(())
    }

    /// A framed reply nobody waits for: dropped when it answers an
    /// unanswered command, else kept as unsolicited.
    fn keep_unless_stale(&mut self, r: RawReply) {
        let head = r.head.trim();
        if self.stale.answers(head) {
            tracing::debug!(echo = head, "late reply to an earlier command dropped");
        } else {
            self.keep_unsolicited(head, r.lines);
        }
    }

    /// Forgets the replies owed: a controller found in ACI mode never
    /// answered the probe, and never will.
    pub fn forget_owed(&mut self) {
        self.stale.clear();
    }

    /// Whether a command's reply is still owed (the next command resyncs).
    pub fn out_of_step(&self) -> bool {
        !self.stale.is_empty()
    }

    /// A bare CR answered by its prompt: every earlier reply is then in.
    pub fn resync(&mut self, timeout: Duration) -> Result<(), ArmError> {
        self.exchange(&Command::Empty, timeout).map(|_| ())
    }

    fn keep_unsolicited(&mut self, head: &str, lines: Vec<String>) {
        if !head.is_empty() {
            self.unsolicited.push(head.to_string());
        }
        self.unsolicited.extend(lines);
    }

    /// Text the controller printed unasked since the last call.
    pub fn take_unsolicited(&mut self) -> Vec<String> {
        std::mem::take(&mut self.unsolicited)
    }

    /// Sends `cmd` and waits up to `timeout` for its reply (resyncing
    /// first, within the same timeout, when the line is out of step).
    /// A halt raised meanwhile ends the wait (the caller sends `HALT`),
    /// except for `HALT` itself and a bare CR while connecting.
    pub fn exchange(&mut self, cmd: &Command, timeout: Duration) -> Result<Reply, ArmError> {
        let bytes = cmd.encode()?;
        let text = cmd.line()?;
        let bare = matches!(cmd, Command::Empty);
        let interruptible = !(matches!(cmd, Command::Halt) || (bare && self.connecting));
        if !bare && !matches!(cmd, Command::Halt) && self.out_of_step() {
            self.resync(timeout)?;
        }
        self.drain()?;
        self.write_raw(&bytes)?;
        let deadline = Instant::now() + timeout;
        loop {
            while let Some(raw) = self.parser.next_reply() {
                if let Some(reply) = self.classify(raw, &text)? {
                    if text.is_empty() {
                        self.stale.clear();
                    }
                    if let Some(error) = reply.lines.iter().find_map(|l| ErrorLine::parse(l)) {
                        return Err(ArmError::Controller {
                            command: text,
                            error,
                        });
                    }
                    return Ok(reply);
                }
            }
            if interruptible && self.halt.take() {
                // The caller sends HALT at once; this reply is owed.
                self.stale.record(&text);
                return Err(ArmError::HaltRequested);
            }
            if Instant::now() >= deadline {
                self.stale.record(&text);
                return Err(ArmError::Timeout {
                    command: if text.is_empty() { "<CR>".into() } else { text },
                    after: timeout,
                });
            }
            self.fill(deadline)?;
        }
    }

    /// Decides whether a framed reply answers `text`: `None` when it is
    /// output nobody asked for (kept as unsolicited).
    fn classify(&mut self, raw: RawReply, text: &str) -> Result<Option<Reply>, ArmError> {
        let head = raw.head.trim();
        if head != text && self.stale.answers(head) {
            tracing::debug!(echo = head, waiting_for = text, "late reply dropped");
            return Ok(None);
        }
        if text.is_empty() {
            if head.is_empty() && self.stale.takes_bare_prompt() {
                tracing::debug!("late prompt of an earlier bare CR dropped");
                return Ok(None);
            }
            // A bare CR echoes nothing; any text before the prompt is stale.
            self.keep_unsolicited(head, Vec::new());
            return Ok(Some(Reply { lines: raw.lines }));
        }
        // Byte for byte: the driver sends upper case, so a letter whose case
        // changed on the way in (one flipped bit) is garbling too; whether
        // the controller would read it the same is not ours to assume.
        if head == text {
            self.echo = Some(true);
            return Ok(Some(Reply { lines: raw.lines }));
        }
        if head.is_empty() {
            if self.echo == Some(true) {
                // With echo on, a reply without the echo is a message the
                // controller printed (and re-prompted) on its own.
                self.keep_unsolicited("", raw.lines);
                return Ok(None);
            }
            self.echo = Some(false);
            return Ok(Some(Reply { lines: raw.lines }));
        }
        if let Some(prefix) = head.strip_suffix(text) {
            // Unasked text without a line break, then the echo.
            self.keep_unsolicited(prefix.trim(), Vec::new());
            self.echo = Some(true);
            return Ok(Some(Reply { lines: raw.lines }));
        }
        Err(ArmError::Echo {
            sent: text.to_string(),
            echoed: head.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;
    use crate::codec::PointName;
    use crate::units::Pulses;

    /// A controller that echoes each line through `garble`, then prompts.
    struct Garbling {
        out: VecDeque<u8>,
        garble: fn(&[u8]) -> Vec<u8>,
    }

    impl Transport for Garbling {
        fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
            let line = bytes.strip_suffix(b"\r").unwrap_or(bytes);
            self.out.extend((self.garble)(line));
            self.out.extend(b"\r\n>>");
            Ok(())
        }

        fn read(&mut self, buf: &mut [u8], _: Duration) -> Result<usize, TransportError> {
            let n = buf.len().min(self.out.len());
            for (b, o) in buf.iter_mut().zip(self.out.drain(..n)) {
                *b = o;
            }
            Ok(n)
        }
    }

    fn point() -> Command {
        Command::Point {
            name: PointName::new("WP004").unwrap(),
            pulses: vec![Pulses(400), Pulses(-100)],
        }
    }

    fn exchange(garble: fn(&[u8]) -> Vec<u8>) -> Result<Reply, ArmError> {
        let port = Garbling {
            out: VecDeque::new(),
            garble,
        };
        Link::new(port, HaltSignal::new()).exchange(&point(), Duration::from_millis(100))
    }

    #[test]
    fn an_echo_answers_only_byte_for_byte() {
        assert!(exchange(|l| l.to_vec()).is_ok());
        // Bit 5 of the `W` flipped on the way in: `POINT #wP004,…`.
        let err = exchange(|l| {
            let mut l = l.to_vec();
            l[7] ^= 0x20;
            l
        })
        .unwrap_err();
        assert!(
            matches!(&err, ArmError::Echo { echoed, .. } if echoed.starts_with("POINT #wP004")),
            "{err}"
        );
    }
}
