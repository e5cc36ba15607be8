//! The controller's motion profiles: the one model of how a CRS arm moves
//! between two configurations at rest, which the simulated controller
//! executes and the planner times its waypoints with.
//!
//! - [`Trapezoid`]: one joint, rest to rest, accelerating at its limit up
//!   to its peak speed, cruising, and braking at the same rate (triangular
//!   when the distance is too short to reach the speed).
//! - [`SyncMove`]: a joint-interpolated move. Every joint runs a trapezoid
//!   of one shape scaled to its distance, so all start and stop together and
//!   the arm travels the straight joint-space line; the joint slowest to
//!   cover its distance sets the shape.
//! - [`per_joint`]: each joint on its own trapezoid at its own limits; the
//!   joints arrive one by one and the path between the ends is no straight
//!   line.
//!
//! Which one the C500 executes (docs/crs-protocol.md): the driver moves by
//! `POINT #WPnnn` + `MOVE #WPnnn` (Profile N), a move to a precision point,
//! and RAPL-II moves interpolate all joints together (§7, S4's stored
//! program): [`SyncMove`]. `JOINT j,deg` moves one joint, for which the two
//! agree. Neither has been timed on a real controller (§11); §6's C500C
//! figures for a 5° J1 move are what to check first.

/// One joint's rest-to-rest profile over `dist` degrees (signed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    dist: f64,
    /// Peak speed reached (deg/s, positive).
    v: f64,
    /// Acceleration and deceleration (deg/s², positive).
    a: f64,
}

impl Trapezoid {
    /// The fastest profile over `dist` under `speed` (deg/s) and `accel`
    /// (deg/s²), both positive. A zero distance takes no time.
    pub fn new(dist: f64, speed: f64, accel: f64) -> Self {
        // Triangular when the speed limit is never reached.
        let v = speed.min((dist.abs() * accel).sqrt());
        Self { dist, v, a: accel }
    }

    /// Signed distance, degrees.
    pub fn dist(&self) -> f64 {
        self.dist
    }

    /// Acceleration and deceleration, deg/s².
    pub fn accel(&self) -> f64 {
        self.a
    }

    /// Seconds from rest to rest.
    pub fn duration(&self) -> f64 {
        if self.dist == 0.0 {
            0.0
        } else {
            self.dist.abs() / self.v + self.v / self.a
        }
    }

    /// Distance travelled (signed, degrees) and velocity (deg/s) `t`
    /// seconds after the start; the end and rest after the duration.
    pub fn sample(&self, t: f64) -> (f64, f64) {
        if self.dist == 0.0 {
            return (0.0, 0.0);
        }
        let (v, a) = (self.v, self.a);
        let total = self.duration();
        let t_acc = v / a;
        let s = self.dist.signum();
        let (d, vel) = if t >= total {
            (self.dist.abs(), 0.0)
        } else if t <= 0.0 {
            (0.0, 0.0)
        } else if t < t_acc {
            (0.5 * a * t * t, a * t)
        } else if t > total - t_acc {
            let r = total - t;
            (self.dist.abs() - 0.5 * a * r * r, a * r)
        } else {
            (0.5 * a * t_acc * t_acc + v * (t - t_acc), v)
        };
        (s * d, s * vel)
    }
}

/// A joint-interpolated move from `from` to `to` (degrees): every joint on
/// the same profile shape, scaled to its distance.
#[derive(Debug, Clone)]
pub struct SyncMove {
    from: Vec<f64>,
    to: Vec<f64>,
    /// The shape: a trapezoid over the path parameter s ∈ [0, 1].
    unit: Trapezoid,
}

impl SyncMove {
    /// The fastest synchronised move under per-joint `speed` (deg/s) and
    /// `accel` (deg/s²) limits, one positive value per joint.
    pub fn new(from: &[f64], to: &[f64], speed: &[f64], accel: &[f64]) -> Self {
        // Joint j covers d_j per unit of s, so s may go at most
        // speed_j / d_j and accelerate at most accel_j / d_j.
        let (mut s_speed, mut s_accel) = (f64::INFINITY, f64::INFINITY);
        for j in 0..from.len() {
            let d = (to[j] - from[j]).abs();
            if d > 0.0 {
                s_speed = s_speed.min(speed[j] / d);
                s_accel = s_accel.min(accel[j] / d);
            }
        }
        let unit = if s_speed.is_finite() {
            Trapezoid::new(1.0, s_speed, s_accel)
        } else {
            Trapezoid::new(0.0, 1.0, 1.0)
        };
        Self {
            from: from.to_vec(),
            to: to.to_vec(),
            unit,
        }
    }

    /// Seconds from rest to rest.
    pub fn duration(&self) -> f64 {
        self.unit.duration()
    }

    /// Joint angles `t` seconds after the start (the ends outside the move).
    pub fn at(&self, t: f64) -> Vec<f64> {
        let s = if self.unit.dist() == 0.0 {
            1.0
        } else {
            self.unit.sample(t).0.min(1.0)
        };
        self.from
            .iter()
            .zip(&self.to)
            .map(|(a, b)| a + (b - a) * s)
            .collect()
    }

    /// Each joint's own profile, the shape scaled to its distance (what a
    /// controller servoing the joints independently is commanded).
    pub fn joint_profiles(&self) -> Vec<Trapezoid> {
        let (v, a) = (self.unit.v, self.unit.a);
        self.from
            .iter()
            .zip(&self.to)
            .map(|(x, y)| {
                let d = y - x;
                if d == 0.0 || self.unit.dist() == 0.0 {
                    Trapezoid::new(0.0, 1.0, 1.0)
                } else {
                    Trapezoid {
                        dist: d,
                        v: v * d.abs(),
                        a: a * d.abs(),
                    }
                }
            })
            .collect()
    }
}

/// Each joint on its own fastest trapezoid from `from` to `to`.
pub fn per_joint(from: &[f64], to: &[f64], speed: &[f64], accel: &[f64]) -> Vec<Trapezoid> {
    from.iter()
        .zip(to)
        .zip(speed.iter().zip(accel))
        .map(|((x, y), (&v, &a))| Trapezoid::new(y - x, v, a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEED: [f64; 3] = [90.0, 90.0, 45.0];
    const ACCEL: [f64; 3] = [360.0, 360.0, 180.0];

    #[test]
    fn a_synchronised_move_ends_at_the_target_within_every_limit() {
        let (a, b) = ([0.0, 10.0, -20.0], [60.0, -10.0, 0.0]);
        let m = SyncMove::new(&a, &b, &SPEED, &ACCEL);
        assert_eq!(m.at(0.0), a.to_vec());
        for (e, t) in m.at(m.duration()).iter().zip(b) {
            assert!((e - t).abs() < 1e-9);
        }
        let dt = 1e-3;
        let (mut prev, mut prev_v) = (m.at(0.0), [0.0; 3]);
        let mut t = dt;
        while t <= m.duration() {
            let p = m.at(t);
            for j in 0..3 {
                let v = (p[j] - prev[j]) / dt;
                assert!(v.abs() <= SPEED[j] * 1.001, "joint {j} speed {v} at {t}");
                let acc = (v - prev_v[j]) / dt;
                assert!(acc.abs() <= ACCEL[j] * 1.05 + 1.0, "joint {j} accel {acc}");
                prev_v[j] = v;
            }
            prev = p;
            t += dt;
        }
    }

    #[test]
    fn joint_profiles_start_and_stop_together_on_the_straight_line() {
        let (a, b) = ([0.0, 10.0, -20.0], [60.0, -10.0, 0.0]);
        let m = SyncMove::new(&a, &b, &SPEED, &ACCEL);
        let joints = m.joint_profiles();
        for p in &joints {
            assert!((p.duration() - m.duration()).abs() < 1e-9);
        }
        for k in 0..=20 {
            let t = m.duration() * k as f64 / 20.0;
            let on_line = m.at(t);
            for (j, p) in joints.iter().enumerate() {
                assert!((a[j] + p.sample(t).0 - on_line[j]).abs() < 1e-9);
            }
        }
        // Per joint, the 60° waist is the last to arrive, no later than
        // the synchronised move, and the others arrive earlier.
        let own = per_joint(&a, &b, &SPEED, &ACCEL);
        let d: Vec<f64> = own.iter().map(Trapezoid::duration).collect();
        assert!((d[0] - m.duration()).abs() < 1e-9);
        assert!(d[1] < d[0] && d[2] < d[0]);
    }

    #[test]
    fn short_moves_are_triangular_and_a_null_move_takes_no_time() {
        // 1° at 360°/s² peaks below the speed limit: t = 2 sqrt(d / a).
        let m = SyncMove::new(&[0.0], &[1.0], &[180.0], &[360.0]);
        assert!((m.duration() - 2.0 * (1.0f64 / 360.0).sqrt()).abs() < 1e-12);
        let t = Trapezoid::new(-1.0, 180.0, 360.0);
        assert!((t.duration() - m.duration()).abs() < 1e-12);
        assert_eq!(t.sample(10.0), (-1.0, 0.0));
        let zero = SyncMove::new(&[5.0], &[5.0], &[1.0], &[1.0]);
        assert_eq!(zero.duration(), 0.0);
        assert_eq!(zero.at(1.0), vec![5.0]);
        assert_eq!(zero.joint_profiles()[0].duration(), 0.0);
    }
}
