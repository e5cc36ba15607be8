//! Joint readings over time, and labels for frames taken between them:
//! linear interpolation between the readings that bracket a frame's time,
//! with an estimate of how far off that can be.

/// Joint angles (degrees) read at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSample {
    pub t_ns: u64,
    pub names: Vec<String>,
    pub deg: Vec<f64>,
}

/// Readings of a fixed set of joints in time order.
#[derive(Debug, Clone, Default)]
pub struct JointTimeline {
    names: Vec<String>,
    t_ns: Vec<u64>,
    deg: Vec<Vec<f64>>,
}

impl JointTimeline {
    /// Adds a reading; names must match the first reading's, and time must
    /// not go backwards (equal times replace the earlier reading).
    pub fn push(&mut self, s: JointSample) -> Result<(), String> {
        if self.t_ns.is_empty() {
            self.names = s.names;
        } else if s.names != self.names {
            return Err(format!(
                "joint names changed from {:?} to {:?}",
                self.names, s.names
            ));
        }
        match self.t_ns.last() {
            Some(&last) if s.t_ns < last => {
                return Err(format!(
                    "joint reading at {} ns is earlier than the previous one at {last} ns",
                    s.t_ns
                ));
            }
            Some(&last) if s.t_ns == last => {
                *self.deg.last_mut().expect("non-empty") = s.deg;
            }
            _ => {
                self.t_ns.push(s.t_ns);
                self.deg.push(s.deg);
            }
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.t_ns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_ns.is_empty()
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Positions of `wanted` among the recorded joints, or the first missing name.
    pub fn indices_of(&self, wanted: &[&str]) -> Result<Vec<usize>, String> {
        wanted
            .iter()
            .map(|w| {
                self.names.iter().position(|n| n == w).ok_or_else(|| {
                    format!("joint `{w}` is not recorded (recorded: {:?})", self.names)
                })
            })
            .collect()
    }

    /// Angles at `t_ns`, interpolated between the bracketing readings when
    /// they are at most `max_gap_ns` apart; `None` outside the readings or
    /// across a longer gap.
    pub fn at(&self, t_ns: u64, max_gap_ns: u64) -> Option<Vec<f64>> {
        let i = self.t_ns.partition_point(|&t| t <= t_ns);
        if i == 0 {
            return None;
        }
        let (t0, a) = (self.t_ns[i - 1], &self.deg[i - 1]);
        if t0 == t_ns {
            return Some(a.clone());
        }
        let (&t1, b) = (self.t_ns.get(i)?, &self.deg[i]);
        if t1 - t0 > max_gap_ns {
            return None;
        }
        let w = (t_ns - t0) as f64 / (t1 - t0) as f64;
        Some(a.iter().zip(b).map(|(x, y)| x + (y - x) * w).collect())
    }
}

/// A label for a frame at some instant, with its estimated uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    pub deg: Vec<f64>,
    /// Per joint: bound on the interpolation error from the acceleration
    /// seen around the instant, plus speed times the readings' timing uncertainty.
    pub sigma_deg: Vec<f64>,
    /// Whether the bracketing readings agree within the stillness tolerance.
    pub still: bool,
}

impl JointTimeline {
    /// The label at `t_ns` from the readings that bracket it (at most
    /// `max_gap_ns` apart). `accel_cap` caps each joint's acceleration
    /// estimate (deg/s², the joint's limit); `timing_ns` is how uncertain
    /// the readings' sample times are; `still_deg` decides `still`.
    pub fn label(
        &self,
        t_ns: u64,
        max_gap_ns: u64,
        accel_cap: &[f64],
        timing_ns: u64,
        still_deg: f64,
    ) -> Option<Label> {
        let deg = self.at(t_ns, max_gap_ns)?;
        let i = self.t_ns.partition_point(|&t| t <= t_ns).max(1) - 1;
        let j = (i + 1).min(self.t_ns.len() - 1);
        let secs = |a: usize, b: usize| (self.t_ns[b] - self.t_ns[a]) as f64 / 1e9;
        let vel = |a: usize, b: usize, k: usize| {
            let dt = secs(a, b);
            if dt > 0.0 {
                (self.deg[b][k] - self.deg[a][k]) / dt
            } else {
                0.0
            }
        };
        let (before, after) = (
            (t_ns - self.t_ns[i]) as f64 / 1e9,
            self.t_ns[j].saturating_sub(t_ns) as f64 / 1e9,
        );
        let mut sigma = Vec::with_capacity(deg.len());
        let mut still = true;
        for k in 0..deg.len() {
            let v = vel(i, j, k);
            still &= (self.deg[j][k] - self.deg[i][k]).abs() <= still_deg;
            // Acceleration around the interval, from the velocity change to
            // its neighbours; the joint's limit where a neighbour is missing.
            let cap = accel_cap.get(k).copied().unwrap_or(f64::MAX);
            let mut a: f64 = 0.0;
            for (p, q) in [(i.wrapping_sub(1), i), (j, j + 1)] {
                if p >= self.t_ns.len() || q >= self.t_ns.len() || p == q {
                    a = cap;
                    continue;
                }
                let span = (secs(p, q) + secs(i, j)) / 2.0;
                if span > 0.0 {
                    a = a.max(((vel(p, q, k) - v) / span).abs());
                }
            }
            let interp = if i == j {
                0.0
            } else {
                a.min(cap) * before * after / 2.0
            };
            sigma.push(interp + v.abs() * timing_ns as f64 / 1e9);
        }
        Some(Label {
            deg,
            sigma_deg: sigma,
            still,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t_ns: u64, deg: &[f64]) -> JointSample {
        JointSample {
            t_ns,
            names: vec!["a".into(), "b".into()],
            deg: deg.to_vec(),
        }
    }

    #[test]
    fn interpolates_between_readings_only() {
        let mut tl = JointTimeline::default();
        tl.push(s(100, &[0.0, 10.0])).unwrap();
        tl.push(s(200, &[10.0, 10.0])).unwrap();
        tl.push(s(1000, &[20.0, 0.0])).unwrap();
        assert_eq!(tl.at(100, 500), Some(vec![0.0, 10.0]));
        assert_eq!(tl.at(150, 500), Some(vec![5.0, 10.0]));
        assert_eq!(tl.at(1000, 500), Some(vec![20.0, 0.0]));
        assert_eq!(tl.at(99, 500), None);
        assert_eq!(tl.at(1001, 500), None);
        assert_eq!(tl.at(600, 500), None, "800 ns gap is too long");
        assert_eq!(tl.at(600, 1000), Some(vec![15.0, 5.0]));
        assert_eq!(tl.indices_of(&["b"]).unwrap(), vec![1]);
        assert!(tl.indices_of(&["c"]).unwrap_err().contains("`c`"));
    }

    #[test]
    fn labels_know_stillness_and_grow_uncertain_where_motion_changes() {
        let mut tl = JointTimeline::default();
        // Still at 0, then 10 deg/s from t = 1 s: readings every 0.1 s.
        for k in 0..30u64 {
            let t = k as f64 * 0.1;
            let q = if t <= 1.0 { 0.0 } else { 10.0 * (t - 1.0) };
            tl.push(s(k * 100_000_000, &[q, 5.0])).unwrap();
        }
        let cap = [1000.0, 1000.0];
        let rest = tl.label(450_000_000, 200_000_000, &cap, 0, 0.01).unwrap();
        assert!(rest.still && rest.sigma_deg == vec![0.0, 0.0], "{rest:?}");
        let start = tl.label(1_050_000_000, 200_000_000, &cap, 0, 0.01).unwrap();
        assert!(!start.still && start.sigma_deg[0] > 0.1, "{start:?}");
        let cruise = tl.label(2_050_000_000, 200_000_000, &cap, 0, 0.01).unwrap();
        assert!((cruise.deg[0] - 10.5).abs() < 1e-9);
        assert!(
            cruise.sigma_deg[0] < 1e-9,
            "constant speed interpolates exactly: {cruise:?}"
        );
        let timed = tl
            .label(2_050_000_000, 200_000_000, &cap, 5_000_000, 0.01)
            .unwrap();
        assert!(
            (timed.sigma_deg[0] - 0.05).abs() < 1e-9,
            "10 deg/s x 5 ms: {timed:?}"
        );
        assert_eq!(timed.sigma_deg[1], 0.0);
    }

    #[test]
    fn names_must_stay_and_time_must_not_go_back() {
        let mut tl = JointTimeline::default();
        tl.push(s(100, &[0.0, 1.0])).unwrap();
        tl.push(s(100, &[2.0, 3.0])).unwrap();
        assert_eq!((tl.len(), tl.at(100, 0)), (1, Some(vec![2.0, 3.0])));
        assert!(tl.push(s(50, &[0.0, 0.0])).is_err());
        let mut other = s(300, &[0.0]);
        other.names = vec!["x".into()];
        assert!(tl.push(other).unwrap_err().contains("names changed"));
    }
}
