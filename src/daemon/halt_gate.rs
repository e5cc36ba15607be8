//! How a halt decided on the control plane reaches the serial thread ahead
//! of any queued work. The decision raises the driver's [`HaltSignal`],
//! which the driver checks inside every wait (a reply, a poll period) and
//! the serial thread checks between commands, so `HALT` goes on the line
//! within one read slice whatever the link is doing; it also marks every
//! plan up to the halted one cancelled, so a plan still queued behind the
//! halt never starts. Each decision and each `HALT` written are recorded
//! (bounded), for the log and for tests that time the two.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use visroad_crs::HaltSignal;

/// Records kept.
const KEPT: usize = 256;

/// One halt decision and when its `HALT` was written.
#[derive(Debug, Clone, PartialEq)]
pub struct HaltRecord {
    /// The plan it stopped (none when the arm was idle).
    pub plan_id: Option<u64>,
    pub reason: &'static str,
    pub decided: Instant,
    /// When the serial thread had `HALT` written and its echo confirmed.
    pub sent: Option<Instant>,
    pub confirmed: bool,
}

#[derive(Debug, Default)]
struct Shared {
    cancelled_through: AtomicU64,
    records: Mutex<VecDeque<HaltRecord>>,
}

/// Shared by the control plane (deciding) and the serial thread (sending).
#[derive(Debug, Clone)]
pub struct HaltGate {
    signal: HaltSignal,
    shared: Arc<Shared>,
}

impl HaltGate {
    /// A gate over the driver's signal.
    pub fn new(signal: HaltSignal) -> Self {
        Self {
            signal,
            shared: Arc::default(),
        }
    }

    fn records(&self) -> std::sync::MutexGuard<'_, VecDeque<HaltRecord>> {
        self.shared
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
    }

    /// Decides a halt: plans up to `plan_id` are cancelled and the driver
    /// is told at once.
    pub fn halt(&self, plan_id: Option<u64>, reason: &'static str) {
        if let Some(p) = plan_id {
            self.shared.cancelled_through.fetch_max(p, Ordering::SeqCst);
        }
        {
            let mut r = self.records();
            if r.len() == KEPT {
                r.pop_front();
            }
            r.push_back(HaltRecord {
                plan_id,
                reason,
                decided: Instant::now(),
                sent: None,
                confirmed: false,
            });
        }
        self.signal.raise();
    }

    /// Whether plan `plan_id` was halted before it could start.
    pub fn cancelled(&self, plan_id: u64) -> bool {
        plan_id <= self.shared.cancelled_through.load(Ordering::SeqCst)
    }

    /// Takes a pending request the driver has not served (the serial
    /// thread then sends `HALT` itself).
    pub fn take_pending(&self) -> bool {
        self.signal.take()
    }

    /// A `HALT` went out at `at`: it serves every decision not yet served.
    /// Returns the plan ids served, for the log.
    pub fn sent(&self, at: Instant, confirmed: bool) -> Vec<Option<u64>> {
        let mut served = Vec::new();
        for r in self.records().iter_mut().filter(|r| r.sent.is_none()) {
            r.sent = Some(at);
            r.confirmed = confirmed;
            served.push(r.plan_id);
        }
        served
    }

    /// When the last `HALT` went out, if one has.
    pub fn last_sent(&self) -> Option<(Instant, bool)> {
        self.records()
            .iter()
            .rev()
            .find_map(|r| r.sent.map(|s| (s, r.confirmed)))
    }

    /// Every decision kept, oldest first.
    pub fn history(&self) -> Vec<HaltRecord> {
        self.records().iter().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_halt_cancels_its_plan_and_the_ones_before_it() {
        let g = HaltGate::new(HaltSignal::new());
        assert!(!g.cancelled(1));
        g.halt(Some(3), "Preempted");
        assert!(g.cancelled(1) && g.cancelled(3) && !g.cancelled(4));
        g.halt(Some(2), "Halted");
        assert!(g.cancelled(3), "the mark never goes back");
        assert!(g.take_pending() && !g.take_pending());
        let at = Instant::now();
        assert_eq!(g.sent(at, true), vec![Some(3), Some(2)]);
        assert!(g.sent(at, true).is_empty(), "each decision is served once");
        assert_eq!(g.last_sent(), Some((at, true)));
        assert_eq!(g.history().len(), 2);
    }
}
