//! Seconds and rates as the configuration and the command line give them,
//! checked once and turned into [`Duration`]s here.
//!
//! `Duration::from_secs_f64` panics on NaN, on negative and on huge values,
//! `f64::clamp` lets NaN through, and `Instant + Duration` panics when the
//! sum overflows; so a seconds value is never converted anywhere else. Each
//! key or flag has a named [`SecondsLimit`] (a rate a [`RateLimit`]):
//! validation and argument parsing refuse a value outside it with the range
//! in the message, and [`from_validated`] converts what passed.

use std::time::Duration;

/// The closed range `[min_s, max_s]` one seconds value may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondsLimit {
    pub min_s: f64,
    pub max_s: f64,
}

/// Timeouts and deadlines of the controller (`crs.home_timeout_s`, `crs.deadline_cap_s`).
pub const CONTROLLER_TIMEOUT: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 86_400.0,
};
/// Time added to every move's deadline (`crs.deadline_slack_s`); zero allowed.
pub const DEADLINE_SLACK: SecondsLimit = SecondsLimit {
    min_s: 0.0,
    max_s: 3_600.0,
};
/// The daemon's supervision times and poll period (`daemon.*_s`).
pub const SUPERVISION: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 3_600.0,
};
/// When the simulated controller falls silent (`crs.sim.silent_after_s`);
/// zero: never.
pub const SIM_FAULT: SecondsLimit = SecondsLimit {
    min_s: 0.0,
    max_s: 86_400.0,
};
/// How long the simulated arm holds still at a target (`dataset.dwell_s`).
pub const DWELL: SecondsLimit = SecondsLimit {
    min_s: 0.0,
    max_s: 3_600.0,
};
/// How long `visroad collect` holds the arm still at each target (`--hold`).
pub const HOLD: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 3_600.0,
};
/// The period of the simulated brightness drift (`sim.drift_period_s`).
pub const DRIFT_PERIOD: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 86_400.0,
};
/// The simulated light steps' period and ramp (`sim.light_step_period_s`,
/// `sim.light_step_ramp_s`).
pub const LIGHT_STEP: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 86_400.0,
};
/// How long a camera's view must stay implausible (or sane again) before
/// its health changes (`vision.health.hold_s`).
pub const VIEW_HOLD: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 3_600.0,
};
/// How long live obstacles must persist and are kept
/// (`daemon.obstacle_persist_s`, `daemon.obstacle_keep_s`); zero: at once.
pub const OBSTACLE: SecondsLimit = SecondsLimit {
    min_s: 0.0,
    max_s: 3_600.0,
};
/// How long `visroad goal` lets the daemon be silent (`--timeout-s`). The
/// daemon's status comes every 0.25 s, so a limit under a second would call
/// a live but busy daemon hung.
pub const GOAL_WAIT: SecondsLimit = SecondsLimit {
    min_s: 1.0,
    max_s: 86_400.0,
};
/// How long `visroad halt` waits for the daemon's answer (`--timeout-s`).
pub const HALT_WAIT: SecondsLimit = SecondsLimit {
    min_s: 0.1,
    max_s: 3_600.0,
};
/// How long `visroad record` records (`--duration`): up to 30 days.
pub const RECORDING: SecondsLimit = SecondsLimit {
    min_s: 0.001,
    max_s: 2_592_000.0,
};
/// The largest `max_s` of the limits above: [`from_validated`] never returns more.
pub const MAX_S: f64 = 2_592_000.0;

/// The largest millisecond timeout a `*_ms` key may give (one day), so
/// that `Instant::now() + timeout` cannot overflow.
pub const MAX_MS: u64 = 86_400_000;

impl SecondsLimit {
    /// `v` as a [`Duration`], or what was expected and what was got.
    pub fn check(&self, v: f64) -> Result<Duration, String> {
        if v >= self.min_s && v <= self.max_s {
            Ok(convert(v))
        } else {
            Err(format!(
                "must be within {}..={} seconds, got {v}",
                self.min_s, self.max_s
            ))
        }
    }

    /// Parses a command-line value (clap's `value_parser`), then [`Self::check`]s it.
    pub fn parse(&self, text: &str) -> Result<Duration, String> {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not a number of seconds"))?;
        self.check(v)
    }
}

/// The closed range `[min_hz, max_hz]` one rate may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit {
    pub min_hz: f64,
    pub max_hz: f64,
}

/// Frame rates of simulated and real cameras and of imported datasets.
pub const FRAME_RATE: RateLimit = RateLimit {
    min_hz: 0.1,
    max_hz: 1_000.0,
};
/// How often `visroad record` reads the controller's position (`record.joints_hz`).
pub const POLL_RATE: RateLimit = RateLimit {
    min_hz: 0.01,
    max_hz: 100.0,
};

impl RateLimit {
    /// The period of `hz`, or what was expected and what was got.
    pub fn period(&self, hz: f64) -> Result<Duration, String> {
        if hz >= self.min_hz && hz <= self.max_hz {
            Ok(convert(1.0 / hz))
        } else {
            Err(format!(
                "must be within {}..={} Hz, got {hz}",
                self.min_hz, self.max_hz
            ))
        }
    }
}

/// A seconds value of a validated configuration. Validation held every
/// seconds key to its limit, so this converts it exactly; a value changed
/// after validation is clamped into `[0, MAX_S]` (NaN to zero) rather than
/// panicking.
pub fn from_validated(v: f64) -> Duration {
    convert(v)
}

/// The one conversion: total over every `f64`.
fn convert(v: f64) -> Duration {
    if v.is_nan() {
        return Duration::ZERO;
    }
    Duration::from_secs_f64(v.clamp(0.0, MAX_S))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_outside_the_limit_are_refused_with_the_range() {
        for v in [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e300, 1e-300, 86_400.5] {
            let e = CONTROLLER_TIMEOUT.check(v).unwrap_err();
            assert!(e.contains("0.001..=86400 seconds"), "{v}: {e}");
        }
        assert_eq!(
            CONTROLLER_TIMEOUT.check(1.5),
            Ok(Duration::from_millis(1500))
        );
        assert_eq!(DWELL.check(0.0), Ok(Duration::ZERO));
        assert!(GOAL_WAIT.parse("nan").unwrap_err().contains("got NaN"));
        assert!(GOAL_WAIT.parse("x").unwrap_err().contains("`x`"));
        assert_eq!(HALT_WAIT.parse(" 2 "), Ok(Duration::from_secs(2)));
    }

    #[test]
    fn rates_give_bounded_periods() {
        assert_eq!(FRAME_RATE.period(4.0), Ok(Duration::from_millis(250)));
        for hz in [f64::NAN, 0.0, 1e-300, -30.0, 1e9] {
            assert!(FRAME_RATE.period(hz).is_err(), "{hz}");
        }
        assert!(
            POLL_RATE
                .period(1e-300)
                .unwrap_err()
                .contains("0.01..=100 Hz")
        );
    }

    #[test]
    fn every_limit_fits_the_conversion_and_no_value_panics() {
        for l in [
            CONTROLLER_TIMEOUT,
            DEADLINE_SLACK,
            SUPERVISION,
            DWELL,
            HOLD,
            DRIFT_PERIOD,
            GOAL_WAIT,
            HALT_WAIT,
            RECORDING,
        ] {
            assert!(
                l.min_s >= 0.0 && l.min_s <= l.max_s && l.max_s <= MAX_S,
                "{l:?}"
            );
        }
        for r in [FRAME_RATE, POLL_RATE] {
            assert!(r.min_hz > 0.0 && 1.0 / r.min_hz <= MAX_S, "{r:?}");
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -5.0, 1e300] {
            assert!(from_validated(v) <= Duration::from_secs_f64(MAX_S));
        }
        assert_eq!(from_validated(0.35), Duration::from_secs_f64(0.35));
    }
}
