//! Units on the wire made explicit in types: degrees at the API, encoder
//! pulses in precision points, percent of full speed in `SPEED`. Each type
//! formats itself the one way the controller reads it.

use std::fmt;

/// An angle or angle difference in degrees. Written with an explicit sign
/// and exactly 3 decimals (`+12.500`), never in exponent form.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Degrees(pub f64);

impl fmt::Display for Degrees {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `-0.000` would read as a negative move; the controller should see `+0.000`.
        let v = (self.0 * 1000.0).round() / 1000.0;
        let v = if v == 0.0 { 0.0 } else { v };
        write!(f, "{v:+.3}")
    }
}

/// An encoder position or count, written as a signed integer (`+35000`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pulses(pub i64);

impl fmt::Display for Pulses {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:+}", self.0)
    }
}

/// A speed as percent of the controller's full speed, 1 to 100.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Percent(u8);

impl Percent {
    /// `None` unless `v` is within 1..=100.
    pub fn new(v: u8) -> Option<Self> {
        (1..=100).contains(&v).then_some(Self(v))
    }

    /// The value, 1 to 100.
    pub fn get(self) -> u8 {
        self.0
    }

    /// The value as a fraction of full speed (0.01 to 1.0).
    pub fn fraction(self) -> f64 {
        f64::from(self.0) / 100.0
    }
}

impl fmt::Display for Percent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_forms() {
        assert_eq!(Degrees(12.5).to_string(), "+12.500");
        assert_eq!(Degrees(-0.0004).to_string(), "+0.000");
        assert_eq!(Degrees(-1.0005).to_string(), "-1.001");
        assert_eq!(Degrees(-0.0).to_string(), "+0.000");
        assert_eq!(Degrees(1e12).to_string(), "+1000000000000.000");
        assert_eq!(Pulses(-114).to_string(), "-114");
        assert_eq!(Pulses(35000).to_string(), "+35000");
        assert_eq!(Percent::new(50).unwrap().to_string(), "50");
        assert!(Percent::new(0).is_none() && Percent::new(101).is_none());
    }
}
