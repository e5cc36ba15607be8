//! Commands whose replies were never read: a command that timed out or
//! was cut short by a halt may still be answered later, and its echo must
//! then be recognised as a late answer to that command (and dropped), not
//! taken as a garbled echo of the command in flight. A resync (a bare CR
//! answered by its prompt) proves every earlier reply has arrived, since
//! the controller answers in order, and so empties the list.

use std::collections::VecDeque;

/// More unanswered commands than this between two resyncs means the line
/// is far gone; the oldest are forgotten.
const KEPT: usize = 8;

#[derive(Debug, Default)]
pub struct Stale {
    texts: VecDeque<String>,
    /// Prompts owed to bare CRs that timed out: they echo nothing, so the
    /// first empty-headed replies a resync sees are theirs, not its own.
    bare: usize,
}

impl Stale {
    /// `text` was sent and its reply not (fully) read.
    pub fn record(&mut self, text: &str) {
        if text.is_empty() {
            self.bare = (self.bare + 1).min(KEPT);
            return;
        }
        if self.texts.len() == KEPT {
            self.texts.pop_front();
        }
        self.texts.push_back(text.to_ascii_uppercase());
    }

    pub fn is_empty(&self) -> bool {
        self.texts.is_empty() && self.bare == 0
    }

    /// Whether an empty-headed reply is the prompt owed to an earlier bare
    /// CR (one fewer is owed then).
    pub fn takes_bare_prompt(&mut self) -> bool {
        let owed = self.bare > 0;
        self.bare = self.bare.saturating_sub(1);
        owed
    }

    /// Whether a framed reply with echo `head` answers an unanswered
    /// command (also after unasked text without a line break before it).
    pub fn answers(&self, head: &str) -> bool {
        let head = head.trim().to_ascii_uppercase();
        !head.is_empty() && self.texts.iter().any(|t| head.ends_with(t.as_str()))
    }

    /// Every earlier reply has arrived.
    pub fn clear(&mut self) {
        self.texts.clear();
        self.bare = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_echo_is_recognised_until_a_resync() {
        let mut s = Stale::default();
        assert!(!s.answers("W2"));
        s.record("W2");
        s.record("");
        assert!(s.answers("w2") && s.answers("xx W2") && !s.answers("HALT"));
        assert!(!s.answers(""), "an empty echo answers no command");
        assert!(s.takes_bare_prompt() && !s.takes_bare_prompt());
        assert!(!s.is_empty(), "W2 is still owed");
        s.clear();
        assert!(s.is_empty() && !s.answers("W2"));
        for k in 0..20 {
            s.record(&format!("POINT #WP{k:03}"));
        }
        assert!(s.answers("POINT #WP019") && !s.answers("POINT #WP000"));
    }
}
