//! Per-thread heartbeats. Every long-lived thread beats once per loop; the
//! watchdog is fed only while every beat is fresh, so a stuck capture or
//! serial thread gets the whole daemon restarted by systemd.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// One thread's heartbeat, cheap to clone and to beat.
#[derive(Clone)]
pub struct Heartbeat {
    name: &'static str,
    epoch: Instant,
    last_us: Arc<AtomicU64>,
}

impl Heartbeat {
    pub fn beat(&self) {
        self.last_us
            .store(self.epoch.elapsed().as_micros() as u64, Ordering::Relaxed);
    }

    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Time since the last beat.
    pub fn age(&self) -> Duration {
        let now = self.epoch.elapsed().as_micros() as u64;
        Duration::from_micros(now.saturating_sub(self.last_us.load(Ordering::Relaxed)))
    }
}

/// All heartbeats of the daemon (a clone watches the same threads).
#[derive(Clone)]
pub struct Health {
    epoch: Instant,
    beats: Vec<Heartbeat>,
}

impl Health {
    pub fn new() -> Self {
        Self {
            epoch: Instant::now(),
            beats: Vec::new(),
        }
    }

    /// A new heartbeat for thread `name`, counted as fresh now.
    pub fn register(&mut self, name: &'static str) -> Heartbeat {
        let hb = Heartbeat {
            name,
            epoch: self.epoch,
            last_us: Arc::new(AtomicU64::new(0)),
        };
        hb.beat();
        self.beats.push(hb.clone());
        hb
    }

    /// The first thread whose last beat is older than `max_age`, if any.
    pub fn stale(&self, max_age: Duration) -> Option<&'static str> {
        self.beats
            .iter()
            .find(|b| b.age() > max_age)
            .map(|b| b.name)
    }
}

impl Default for Health {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_that_stops_beating_goes_stale() {
        let mut h = Health::new();
        let a = h.register("camera0");
        let b = h.register("serial");
        assert_eq!(h.stale(Duration::from_millis(50)), None);
        std::thread::sleep(Duration::from_millis(80));
        a.beat();
        assert_eq!(h.stale(Duration::from_millis(50)), Some("serial"));
        b.beat();
        assert_eq!(h.stale(Duration::from_millis(50)), None);
    }
}
