//! When the cameras and the controller disagree long enough to halt: a run
//! of confident estimates, each beyond `daemon.divergence_deg` of the
//! controller, lasting longer than `daemon.divergence_s`. Uncertain
//! estimates are no evidence either way, so they neither start nor end a
//! run; but a run only holds across them while its divergent estimates are
//! no further apart than the hold time, since two divergent estimates
//! seconds apart, with the arm crossing poses the model never saw between
//! them, say nothing of the time between.

use std::time::Duration;

/// The current run of divergent estimates, by capture time.
#[derive(Debug, Clone, Default)]
pub struct DivergenceWatch {
    /// Capture times of the run's first and latest divergent estimates.
    run: Option<(u64, u64)>,
}

impl DivergenceWatch {
    /// Forgets the run (a new motion, or none).
    pub fn reset(&mut self) {
        self.run = None;
    }

    /// Takes a confident estimate captured at `t_ns`, `worst_deg` from the
    /// controller on its worst joint; returns how long the divergence has
    /// held once that exceeds `hold`.
    pub fn observe(
        &mut self,
        t_ns: u64,
        worst_deg: f64,
        limit_deg: f64,
        hold: Duration,
    ) -> Option<Duration> {
        if worst_deg <= limit_deg {
            self.run = None;
            return None;
        }
        let start = match self.run {
            Some((start, last)) if t_ns.saturating_sub(last) <= hold.as_nanos() as u64 => start,
            _ => t_ns,
        };
        self.run = Some((start, t_ns));
        let held = Duration::from_nanos(t_ns.saturating_sub(start));
        (held > hold).then_some(held)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMIT: f64 = 6.0;
    const HOLD: Duration = Duration::from_millis(500);
    const FRAME: u64 = 33_333_333;

    fn feed(w: &mut DivergenceWatch, from_frame: u64, frames: u64, worst: f64) -> Option<Duration> {
        (from_frame..from_frame + frames)
            .filter_map(|k| w.observe(k * FRAME, worst, LIMIT, HOLD))
            .next()
    }

    #[test]
    fn a_divergence_held_past_the_hold_time_trips() {
        let mut w = DivergenceWatch::default();
        assert_eq!(feed(&mut w, 0, 15, 7.0), None, "0.47 s is not enough");
        let held = feed(&mut w, 15, 2, 7.0).expect("0.53 s is");
        assert!(held > HOLD && held < HOLD + Duration::from_millis(40));
    }

    #[test]
    fn an_estimate_within_the_limit_ends_the_run() {
        let mut w = DivergenceWatch::default();
        assert_eq!(feed(&mut w, 0, 12, 7.0), None);
        assert_eq!(feed(&mut w, 12, 1, 5.0), None);
        assert_eq!(feed(&mut w, 13, 12, 7.0), None, "a new run, 0.37 s long");
        w.reset();
        assert_eq!(feed(&mut w, 25, 12, 7.0), None);
    }

    #[test]
    fn uncertain_frames_bridge_short_gaps_but_not_long_ones() {
        // Divergent every third frame, uncertain (not observed) between.
        let mut w = DivergenceWatch::default();
        let tripped = (0..30)
            .step_by(3)
            .find_map(|k| w.observe(k * FRAME, 7.0, LIMIT, HOLD));
        assert!(tripped.is_some(), "flickering confidence still trips");
        // Two divergent estimates 2.6 s apart, nothing confident between.
        let mut w = DivergenceWatch::default();
        assert_eq!(w.observe(0, 10.0, LIMIT, HOLD), None);
        assert_eq!(w.observe(78 * FRAME, 6.5, LIMIT, HOLD), None);
        assert_eq!(
            feed(&mut w, 79, 14, 6.5),
            None,
            "the run started at frame 78"
        );
        assert!(feed(&mut w, 93, 2, 6.5).is_some());
    }
}
