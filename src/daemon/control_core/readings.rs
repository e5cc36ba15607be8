//! The controller's recent position readings: the freshest one for
//! planning, and the position at any instant between two of them for
//! comparing with a camera estimate captured then.

use std::collections::VecDeque;

use crate::daemon::serial::Reading;

/// Readings kept for interpolation.
const KEPT: usize = 256;

#[derive(Debug, Default)]
pub struct Readings {
    kept: VecDeque<Reading>,
}

impl Readings {
    /// Keeps `r` unless it is not newer than the latest.
    pub fn push(&mut self, r: Reading) {
        if self.kept.back().is_some_and(|b| b.t_ns >= r.t_ns) {
            return;
        }
        self.kept.push_back(r);
        while self.kept.len() > KEPT {
            self.kept.pop_front();
        }
    }

    pub fn latest(&self) -> Option<&Reading> {
        self.kept.back()
    }

    /// The latest reading when it was taken no earlier than `after_ns`
    /// and is at most `max_age_ns` old at `now_ns`. (At the same instant
    /// counts: on the monotonic clock a reading never shares the halt's
    /// nanosecond, and in a dry run's recorded time the halt is instant.)
    pub fn fresh(&self, now_ns: u64, after_ns: u64, max_age_ns: u64) -> Option<&Reading> {
        self.latest()
            .filter(|r| r.t_ns >= after_ns && now_ns.saturating_sub(r.t_ns) <= max_age_ns)
    }

    /// The position at `t_ns`, interpolated between the readings around it.
    pub fn at(&self, t_ns: u64) -> Option<Vec<f64>> {
        let after = self.kept.iter().position(|r| r.t_ns >= t_ns)?;
        if after == 0 {
            return None;
        }
        let (a, b) = (&self.kept[after - 1], &self.kept[after]);
        let span = (b.t_ns - a.t_ns) as f64;
        let w = if span > 0.0 {
            (t_ns - a.t_ns) as f64 / span
        } else {
            1.0
        };
        Some(
            a.joints_deg
                .iter()
                .zip(&b.joints_deg)
                .map(|(x, y)| x + w * (y - x))
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(q: f64, t_ns: u64) -> Reading {
        Reading {
            joints_deg: vec![q, -q],
            t_ns,
        }
    }

    #[test]
    fn control_readings_interpolate_and_judge_freshness() {
        let mut k = Readings::default();
        k.push(r(0.0, 100));
        k.push(r(10.0, 200));
        k.push(r(99.0, 150));
        assert_eq!(k.at(150), Some(vec![5.0, -5.0]));
        assert_eq!(k.at(50), None, "before the first reading");
        assert_eq!(k.at(250), None, "after the last");
        assert!(k.fresh(250, 0, 100).is_some());
        assert!(k.fresh(350, 0, 100).is_none(), "too old");
        assert!(k.fresh(250, 201, 100).is_none(), "not after the halt");
        assert!(k.fresh(250, 200, 100).is_some(), "at the halt's instant");
    }
}
