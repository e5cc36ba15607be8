//! Joint-space motion with a velocity- and acceleration-limited
//! (trapezoidal) profile, synchronised so that every joint starts and stops
//! together, as a controller executes a joint-interpolated move.

/// A straight joint-space move from `from` to `to` (degrees) under per-joint
/// speed (deg/s) and acceleration (deg/s²) limits.
#[derive(Debug, Clone)]
pub struct Move {
    from: Vec<f64>,
    to: Vec<f64>,
    /// Limits of the normalised path parameter s in [0, 1].
    s_speed: f64,
    s_accel: f64,
    duration: f64,
}

impl Move {
    /// Plans the move; `speed` and `accel` hold one positive limit per joint.
    pub fn new(from: &[f64], to: &[f64], speed: &[f64], accel: &[f64]) -> Self {
        let mut s_speed = f64::INFINITY;
        let mut s_accel = f64::INFINITY;
        for j in 0..from.len() {
            let d = (to[j] - from[j]).abs();
            if d > 0.0 {
                s_speed = s_speed.min(speed[j] / d);
                s_accel = s_accel.min(accel[j] / d);
            }
        }
        let duration = if s_speed.is_finite() {
            trapezoid_duration(s_speed, s_accel)
        } else {
            0.0
        };
        Self {
            from: from.to_vec(),
            to: to.to_vec(),
            s_speed,
            s_accel,
            duration,
        }
    }

    /// Time the move takes, in seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Joint angles at time `t` after the start (clamped to the ends).
    pub fn at(&self, t: f64) -> Vec<f64> {
        let s = if self.duration > 0.0 {
            trapezoid_position(self.s_speed, self.s_accel, t.clamp(0.0, self.duration))
        } else {
            1.0
        };
        self.from
            .iter()
            .zip(&self.to)
            .map(|(a, b)| a + (b - a) * s.min(1.0))
            .collect()
    }
}

/// Duration of a unit-length trapezoidal (or triangular) profile.
fn trapezoid_duration(v: f64, a: f64) -> f64 {
    if v * v / a >= 1.0 {
        2.0 * (1.0 / a).sqrt()
    } else {
        1.0 / v + v / a
    }
}

/// Position along a unit-length profile at time `t`.
fn trapezoid_position(v: f64, a: f64, t: f64) -> f64 {
    let total = trapezoid_duration(v, a);
    let v_peak = if v * v / a >= 1.0 { (a).sqrt() } else { v };
    let t_acc = v_peak / a;
    if t < t_acc {
        0.5 * a * t * t
    } else if t > total - t_acc {
        let r = total - t;
        1.0 - 0.5 * a * r * r
    } else {
        0.5 * a * t_acc * t_acc + v_peak * (t - t_acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_exactly_at_the_target_and_respects_limits() {
        let speed = [90.0, 90.0, 45.0];
        let accel = [360.0, 360.0, 180.0];
        let m = Move::new(&[0.0, 10.0, -20.0], &[60.0, -10.0, 0.0], &speed, &accel);
        assert_eq!(m.at(0.0), vec![0.0, 10.0, -20.0]);
        let end = m.at(m.duration());
        for (e, t) in end.iter().zip([60.0, -10.0, 0.0]) {
            assert!((e - t).abs() < 1e-9);
        }
        let dt = 1e-3;
        let mut prev = m.at(0.0);
        let mut prev_v = [0.0; 3];
        let mut t = dt;
        while t <= m.duration() {
            let p = m.at(t);
            for j in 0..3 {
                let v = (p[j] - prev[j]) / dt;
                assert!(v.abs() <= speed[j] * 1.001, "joint {j} speed {v} at {t}");
                let acc = (v - prev_v[j]) / dt;
                assert!(
                    acc.abs() <= accel[j] * 1.05 + 1.0,
                    "joint {j} accel {acc} at {t}"
                );
                prev_v[j] = v;
            }
            prev = p;
            t += dt;
        }
    }

    #[test]
    fn short_moves_are_triangular() {
        // 1 degree at 360 deg/s² peaks below the speed limit: t = 2 sqrt(d/a).
        let m = Move::new(&[0.0], &[1.0], &[180.0], &[360.0]);
        assert!((m.duration() - 2.0 * (1.0f64 / 360.0).sqrt()).abs() < 1e-12);
        let zero = Move::new(&[5.0], &[5.0], &[1.0], &[1.0]);
        assert_eq!(zero.duration(), 0.0);
        assert_eq!(zero.at(1.0), vec![5.0]);
    }
}
