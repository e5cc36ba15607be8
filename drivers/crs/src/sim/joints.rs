//! Each simulated joint follows its own profile in time: the trapezoid
//! the machine gives it ([`crate::motion`]; for a move, its share of the
//! synchronised joint-interpolated move, so all joints arrive together and
//! the per-axis `DONE` flags drop together as the C500's would for a
//! `MOVE`); `HALT` brakes every joint at its acceleration limit; an e-stop
//! stops it where it is. A new move starts from where the joint is (the
//! simulator does not queue motions).

use std::time::Instant;

use crate::motion::Trapezoid;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Profile {
    Hold,
    /// Rest to rest.
    Trapezoid(Trapezoid),
    /// From speed `v0` (signed) to rest at `a`.
    Brake {
        v0: f64,
        a: f64,
    },
}

/// One joint's motion since `t0`, from `p0` degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMotion {
    t0: Instant,
    p0: f64,
    profile: Profile,
}

impl JointMotion {
    pub fn hold(at: Instant, p: f64) -> Self {
        Self {
            t0: at,
            p0: p,
            profile: Profile::Hold,
        }
    }

    /// A move to `target` starting now from wherever the joint is, on its
    /// own fastest trapezoid.
    #[cfg(test)]
    pub fn to(&self, now: Instant, target: f64, speed: f64, accel: f64) -> Self {
        let p0 = self.position(now);
        self.along(now, Trapezoid::new(target - p0, speed, accel))
    }

    /// `profile` starting now from wherever the joint is (at rest: the
    /// machine starts moves after the previous one ended or braked).
    pub fn along(&self, now: Instant, profile: Trapezoid) -> Self {
        let p0 = self.position(now);
        if profile.dist() == 0.0 {
            return Self::hold(now, p0);
        }
        Self {
            t0: now,
            p0,
            profile: Profile::Trapezoid(profile),
        }
    }

    /// Decelerate to rest at `accel` from the current speed.
    pub fn brake(&self, now: Instant, accel: f64) -> Self {
        let (p0, v0) = self.sample(now);
        if v0 == 0.0 {
            return Self::hold(now, p0);
        }
        Self {
            t0: now,
            p0,
            profile: Profile::Brake { v0, a: accel },
        }
    }

    /// Stop dead where the joint is (e-stop, limp).
    pub fn stop(&self, now: Instant) -> Self {
        Self::hold(now, self.position(now))
    }

    fn duration(&self) -> f64 {
        match self.profile {
            Profile::Hold => 0.0,
            Profile::Trapezoid(p) => p.duration(),
            Profile::Brake { v0, a } => v0.abs() / a,
        }
    }

    /// Position (degrees) and velocity (degrees/s) at `now`.
    pub fn sample(&self, now: Instant) -> (f64, f64) {
        let t = now.saturating_duration_since(self.t0).as_secs_f64();
        match self.profile {
            Profile::Hold => (self.p0, 0.0),
            Profile::Trapezoid(p) => {
                let (d, v) = p.sample(t);
                (self.p0 + d, v)
            }
            Profile::Brake { v0, a } => {
                let t = t.min(v0.abs() / a);
                let s = v0.signum();
                (self.p0 + v0 * t - s * 0.5 * a * t * t, v0 - s * a * t)
            }
        }
    }

    pub fn position(&self, now: Instant) -> f64 {
        self.sample(now).0
    }

    /// The joint's `DONE` flag: no motion left.
    pub fn done(&self, now: Instant) -> bool {
        now.saturating_duration_since(self.t0).as_secs_f64() >= self.duration()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn trapezoid_reaches_the_target_within_limits() {
        let t0 = Instant::now();
        let m = JointMotion::hold(t0, 10.0).to(t0, -50.0, 90.0, 360.0);
        let total = m.duration();
        assert!((total - (60.0 / 90.0 + 90.0 / 360.0)).abs() < 1e-12);
        let mut prev = m.sample(t0);
        for k in 1..=1000 {
            let t = t0 + Duration::from_secs_f64(total * k as f64 / 1000.0);
            let (p, v) = m.sample(t);
            assert!(v.abs() <= 90.0 + 1e-9 && p <= prev.0 + 1e-12 && p >= -50.0 - 1e-9);
            prev = (p, v);
        }
        assert!(m.done(t0 + Duration::from_secs_f64(total)));
        assert_eq!(m.position(t0 + Duration::from_secs(5)), -50.0);
        assert!(!m.done(t0 + Duration::from_secs_f64(total * 0.5)));
    }

    #[test]
    fn short_moves_are_triangular_and_brakes_stop() {
        let t0 = Instant::now();
        let m = JointMotion::hold(t0, 0.0).to(t0, 1.0, 180.0, 360.0);
        assert!((m.duration() - 2.0 * (1.0f64 / 360.0).sqrt()).abs() < 1e-12);
        let mid = t0 + Duration::from_secs_f64(m.duration() / 2.0);
        let b = m.brake(mid, 360.0);
        let (p, v) = m.sample(mid);
        assert!(v > 0.0);
        let end = mid + Duration::from_secs(1);
        assert!((b.position(end) - (p + v * v / 720.0)).abs() < 1e-9);
        assert!(b.done(end) && b.sample(end).1.abs() < 1e-12);
    }
}
