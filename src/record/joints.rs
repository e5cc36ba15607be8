//! Joint readings over time, and labels for frames taken between them:
//! linear interpolation between the readings that bracket a frame's time.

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
