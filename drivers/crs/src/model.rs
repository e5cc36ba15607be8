//! The arm as the driver sees it: per-joint limits and speeds, and the
//! per-model pulse table that converts the degrees of the API to the encoder
//! pulses of precision points (including the A255's coupled wrist). The
//! driver knows nothing else about the arm.

use crate::units::Pulses;

/// One joint's limits (degrees) and speed model.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    pub name: String,
    pub min_deg: f64,
    pub max_deg: f64,
    pub max_speed_deg_s: f64,
    pub max_accel_deg_s2: f64,
}

/// Motor `motor`'s count adds `ratio` times itself to joint `joint`'s
/// count (the A255: J5 = (p4 + p5) / 22.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    pub joint: usize,
    pub motor: usize,
    pub ratio: f64,
}

/// Encoder pulses per degree (signed) per joint, with couplings:
/// `deg[j] = (p[j] + Σ ratio·p[motor]) / pulses_per_deg[j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PulseTable {
    pulses_per_deg: Vec<f64>,
    couplings: Vec<Coupling>,
}

/// A pulse table or arm description that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("pulses_per_deg[{0}] = {1} must be a finite non-zero number")]
    Scale(usize, f64),
    #[error("coupling {0:?} names a joint outside 0..{1} or couples a joint to itself")]
    CouplingIndex(Coupling, usize),
    #[error("coupling {0:?}: a coupled joint cannot drive another coupling")]
    CouplingChain(Coupling),
    #[error("{joints} joints but a pulse table for {table}")]
    Size { joints: usize, table: usize },
    #[error("joint {0}: limits [{1}, {2}] are not an ordered finite range")]
    Limits(String, f64, f64),
    #[error("joint {0}: speed and acceleration must be positive")]
    Speed(String),
    #[error("ready pose has {0} angles for {1} joints")]
    Ready(usize, usize),
}

/// A target the host refuses before anything is sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("target has {got} joint angles; the arm has {expected}")]
    Count { got: usize, expected: usize },
    #[error("joint {joint} ({name}): {value} deg is outside its limits [{min}, {max}]")]
    Outside {
        joint: usize,
        name: String,
        value: f64,
        min: f64,
        max: f64,
    },
}

impl PulseTable {
    pub fn new(pulses_per_deg: Vec<f64>, couplings: Vec<Coupling>) -> Result<Self, ModelError> {
        let n = pulses_per_deg.len();
        for (j, &s) in pulses_per_deg.iter().enumerate() {
            if !(s.is_finite() && s != 0.0) {
                return Err(ModelError::Scale(j, s));
            }
        }
        for c in &couplings {
            if c.joint >= n || c.motor >= n || c.joint == c.motor || !c.ratio.is_finite() {
                return Err(ModelError::CouplingIndex(*c, n));
            }
            if couplings.iter().any(|d| d.joint == c.motor) {
                return Err(ModelError::CouplingChain(*c));
            }
        }
        Ok(Self {
            pulses_per_deg,
            couplings,
        })
    }

    /// The A255 table derived in docs/crs-protocol.md §8 (S2's conversion:
    /// θ2 and θ4 negated, J5 coupled to motor 4).
    pub fn a255() -> Self {
        Self::new(
            vec![200.0, -200.0, 200.0, -44.5, 22.2],
            vec![Coupling {
                joint: 4,
                motor: 3,
                ratio: 1.0,
            }],
        )
        .expect("static table")
    }

    pub fn joints(&self) -> usize {
        self.pulses_per_deg.len()
    }

    /// One pulse's worth of joint `j`, in degrees.
    pub fn resolution_deg(&self, j: usize) -> f64 {
        1.0 / self.pulses_per_deg[j].abs()
    }

    /// Joint angles for encoder counts.
    pub fn to_degrees(&self, pulses: &[i64]) -> Vec<f64> {
        let mut counts: Vec<f64> = pulses.iter().map(|&p| p as f64).collect();
        for c in &self.couplings {
            counts[c.joint] += c.ratio * pulses[c.motor] as f64;
        }
        counts
            .iter()
            .zip(&self.pulses_per_deg)
            .map(|(c, s)| c / s)
            .collect()
    }

    /// Encoder counts (rounded to whole pulses) for joint angles.
    pub fn to_pulses(&self, deg: &[f64]) -> Vec<Pulses> {
        let mut p: Vec<f64> = deg
            .iter()
            .zip(&self.pulses_per_deg)
            .map(|(d, s)| d * s)
            .collect();
        // Motors that drive a coupling are never coupled themselves (checked
        // in `new`), so their counts are final here.
        let plain = p.clone();
        for c in &self.couplings {
            p[c.joint] -= c.ratio * plain[c.motor].round();
        }
        p.iter().map(|v| Pulses(v.round() as i64)).collect()
    }
}

/// Joints, pulse table and READY pose of one arm model.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    pub joints: Vec<JointSpec>,
    pub pulses: PulseTable,
    /// Where `READY` takes the arm, in degrees.
    pub ready_deg: Vec<f64>,
}

impl ArmModel {
    pub fn new(
        joints: Vec<JointSpec>,
        pulses: PulseTable,
        ready_deg: Vec<f64>,
    ) -> Result<Self, ModelError> {
        if joints.len() != pulses.joints() {
            return Err(ModelError::Size {
                joints: joints.len(),
                table: pulses.joints(),
            });
        }
        for j in &joints {
            if !(j.min_deg.is_finite() && j.max_deg.is_finite() && j.min_deg <= j.max_deg) {
                return Err(ModelError::Limits(j.name.clone(), j.min_deg, j.max_deg));
            }
            if !(j.max_speed_deg_s > 0.0 && j.max_accel_deg_s2 > 0.0) {
                return Err(ModelError::Speed(j.name.clone()));
            }
        }
        if ready_deg.len() != joints.len() {
            return Err(ModelError::Ready(ready_deg.len(), joints.len()));
        }
        Ok(Self {
            joints,
            pulses,
            ready_deg,
        })
    }

    pub fn axes(&self) -> usize {
        self.joints.len()
    }

    /// The host-side limit check done before every command that moves.
    pub fn check(&self, target_deg: &[f64]) -> Result<(), LimitError> {
        if target_deg.len() != self.joints.len() {
            return Err(LimitError::Count {
                got: target_deg.len(),
                expected: self.joints.len(),
            });
        }
        for (k, (j, &v)) in self.joints.iter().zip(target_deg).enumerate() {
            if !(v.is_finite() && v >= j.min_deg && v <= j.max_deg) {
                return Err(LimitError::Outside {
                    joint: k,
                    name: j.name.clone(),
                    value: v,
                    min: j.min_deg,
                    max: j.max_deg,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a255_matches_s2_and_round_trips() {
        let t = PulseTable::a255();
        // S2: θ1 = p1/200, θ2 = −p2/200, θ3 = p3/200, θ4 = −p4/44.5, θ5 = (p4+p5)/22.2.
        let p = [2000i64, -4000, 600, -445, 667];
        let d = t.to_degrees(&p);
        let want = [10.0, 20.0, 3.0, 10.0, (-445.0 + 667.0) / 22.2];
        for (a, b) in d.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{d:?}");
        }
        let q = [12.3, -45.6, 78.9, -20.0, 33.3];
        let back = t.to_degrees(&t.to_pulses(&q).iter().map(|p| p.0).collect::<Vec<_>>());
        for j in 0..5 {
            assert!(
                (back[j] - q[j]).abs() <= t.resolution_deg(j),
                "joint {j}: {back:?}"
            );
        }
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(PulseTable::new(vec![1.0, 0.0], vec![]).is_err());
        let c = |joint, motor| Coupling {
            joint,
            motor,
            ratio: 1.0,
        };
        assert!(PulseTable::new(vec![1.0, 1.0], vec![c(1, 1)]).is_err());
        assert!(PulseTable::new(vec![1.0, 1.0], vec![c(1, 2)]).is_err());
        assert!(PulseTable::new(vec![1.0; 3], vec![c(1, 0), c(2, 1)]).is_err());
    }
}
