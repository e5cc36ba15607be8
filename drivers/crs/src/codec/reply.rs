//! Incremental framing of the controller's output (sans-IO).
//!
//! Bytes are pushed in whatever chunks the port delivers. A reply ends at a
//! prompt, a line break followed by `>>` or `O>`; everything from the
//! previous prompt up to it is one reply. Because a reply is only cut at a
//! complete prompt, any chunking of the same bytes gives the same replies.
//! NUL bytes (the ACI reply carries them) are dropped; CR, LF and CR LF all
//! end a line; empty lines carry nothing and are dropped.

/// Which prompt ended a reply. S4 accepts both and does not explain `O>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prompt {
    /// `>>`, the interpreter's prompt.
    Ready,
    /// `O>`, meaning unknown (docs/crs-protocol.md §5.1).
    Other,
}

/// One reply as framed: the text on the prompt's own line (the echo of the
/// command, when echo is on), then the output lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawReply {
    pub head: String,
    pub lines: Vec<String>,
    pub prompt: Prompt,
}

/// A controller error line, `NNN-TEXT.` (e.g. `012-COMMAND ERROR.`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ErrorLine {
    pub code: u16,
    pub text: String,
}

impl std::fmt::Display for ErrorLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:03}-{}.", self.code, self.text)
    }
}

impl ErrorLine {
    /// Parses a whole line of the form `NNN-TEXT.`; anything else is `None`.
    pub fn parse(line: &str) -> Option<Self> {
        let line = line.trim();
        let b = line.as_bytes();
        if b.len() < 6 || !b[..3].iter().all(u8::is_ascii_digit) || b[3] != b'-' {
            return None;
        }
        let text = line[4..].strip_suffix('.')?;
        if text.trim().is_empty() {
            return None;
        }
        Some(Self {
            code: line[..3].parse().ok()?,
            text: text.to_string(),
        })
    }
}

impl RawReply {
    /// The error lines among the output.
    pub fn errors(&self) -> impl Iterator<Item = ErrorLine> + '_ {
        self.lines.iter().filter_map(|l| ErrorLine::parse(l))
    }
}

/// The framer: push bytes, take replies.
#[derive(Debug, Default)]
pub struct ReplyParser {
    buf: Vec<u8>,
}

fn is_break(b: u8) -> bool {
    b == b'\r' || b == b'\n'
}

/// Position just past the first complete prompt, and which prompt it was.
fn find_prompt(buf: &[u8]) -> Option<(usize, usize, Prompt)> {
    buf.windows(3).enumerate().find_map(|(i, w)| {
        if !is_break(w[0]) || w[2] != b'>' {
            return None;
        }
        match w[1] {
            b'>' => Some((i, i + 3, Prompt::Ready)),
            b'O' | b'o' => Some((i, i + 3, Prompt::Other)),
            _ => None,
        }
    })
}

/// Splits text into its first segment and the non-empty lines after it.
fn split_lines(bytes: &[u8]) -> (String, Vec<String>) {
    let text = String::from_utf8_lossy(bytes);
    let mut parts = text.split(['\r', '\n']);
    let head = parts.next().unwrap_or_default().to_string();
    let lines = parts
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect();
    (head, lines)
}

impl ReplyParser {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends bytes from the port.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend(bytes.iter().copied().filter(|&b| b != 0));
    }

    /// The next complete reply, if a prompt has arrived.
    pub fn next_reply(&mut self) -> Option<RawReply> {
        let (start, end, prompt) = find_prompt(&self.buf)?;
        let (head, lines) = split_lines(&self.buf[..start]);
        self.buf.drain(..end);
        Some(RawReply {
            head,
            lines,
            prompt,
        })
    }

    /// Whether bytes are buffered that no prompt has closed yet.
    pub fn has_pending(&self) -> bool {
        !self.buf.is_empty()
    }

    /// Takes the unterminated bytes as text lines (output nobody asked
    /// for, e.g. before a command is sent), leaving the buffer empty.
    pub fn take_pending(&mut self) -> Vec<String> {
        let (head, mut lines) = split_lines(&self.buf);
        self.buf.clear();
        if !head.trim().is_empty() {
            lines.insert(0, head);
        }
        lines
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echo_lines_and_prompt() {
        let mut p = ReplyParser::new();
        p.push(b"W2\r\n\r\nCURRENT ACTUAL POSITION :\r\nNAME x\r\n>");
        assert!(p.next_reply().is_none());
        p.push(b">\x00NO");
        let r = p.next_reply().unwrap();
        assert_eq!(r.head, "W2");
        assert_eq!(r.lines, vec!["CURRENT ACTUAL POSITION :", "NAME x"]);
        assert_eq!(r.prompt, Prompt::Ready);
        assert!(p.has_pending());
        p.push(b"HELP\n\ro>");
        let r = p.next_reply().unwrap();
        assert_eq!((r.head.as_str(), r.prompt), ("NOHELP", Prompt::Other));
        assert!(!p.has_pending());
    }

    #[test]
    fn error_lines() {
        let e = ErrorLine::parse("012-COMMAND ERROR.").unwrap();
        assert_eq!((e.code, e.text.as_str()), (12, "COMMAND ERROR"));
        assert_eq!(e.to_string(), "012-COMMAND ERROR.");
        for bad in [
            "LAST ERROR CODE: 012-COMMAND ERROR.",
            "[00]AUTOEXEC#00005 :019-LINE NOT FOUND.",
            "12-X.",
            "012-COMMAND ERROR",
            "012-.",
        ] {
            assert!(ErrorLine::parse(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn pending_text_is_taken_as_lines() {
        let mut p = ReplyParser::new();
        p.push(b"\r\nSOMETHING\r\nELSE");
        assert!(p.next_reply().is_none());
        assert_eq!(p.take_pending(), vec!["SOMETHING", "ELSE"]);
        assert!(!p.has_pending());
    }
}
