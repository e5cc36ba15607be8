//! Typed RAPL-II commands and their one wire form: upper case, the command
//! word, one space, comma-separated arguments, CR. Every line is checked
//! against the 80-character limit and against anything but printable ASCII,
//! so that 0x1A (which drops a C500 back to ACI) can never be sent.
//!
//! The same type parses typed lines, for the simulated controller: both
//! ends of the link share this one definition of the dialect.

use std::fmt;

use crate::units::{Degrees, Percent, Pulses};

/// Longest command line, without its CR (docs/crs-protocol.md §10 assumption).
pub const MAX_LINE: usize = 80;

/// A precision-point name: `#` and 1 to 7 letters or digits, starting with
/// a letter (`#WP001`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PointName(String);

impl PointName {
    /// `None` unless `name` (without the `#`) is 1 to 7 ASCII letters or
    /// digits starting with a letter; stored upper case.
    pub fn new(name: &str) -> Option<Self> {
        let ok = (1..=7).contains(&name.len())
            && name.bytes().all(|b| b.is_ascii_alphanumeric())
            && name.as_bytes()[0].is_ascii_alphabetic();
        ok.then(|| Self(name.to_ascii_uppercase()))
    }
}

impl fmt::Display for PointName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// The commands this crate speaks (docs/crs-protocol.md §4.1, §10).
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// A bare CR: asks for a fresh prompt.
    Empty,
    /// Turn off command completion and prompting.
    Nohelp,
    Status,
    /// Actual position, once.
    W2,
    Speed(Percent),
    /// Relative move of one axis (1-based). Never retried by the driver.
    Joint {
        axis: u8,
        delta: Degrees,
    },
    /// Define a precision point in encoder pulses, one per axis.
    Point {
        name: PointName,
        pulses: Vec<Pulses>,
    },
    /// Joint-interpolated move to a precision point.
    Move(PointName),
    Ready,
    Home,
    Limp,
    Nolimp,
    Halt,
}

/// A command that cannot be put on the wire.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("command `{line}` is {len} characters, over the controller's {MAX_LINE}")]
    TooLong { line: String, len: usize },
    #[error("command `{0}` holds a byte that is not printable ASCII")]
    NotPrintable(String),
    #[error("command `{0}` holds a value that is not a finite number")]
    NotFinite(String),
}

/// A typed line the controller does not understand.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{line}`: {message}")]
pub struct ParseCommandError {
    pub line: String,
    pub message: String,
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Command::Empty => Ok(()),
            Command::Nohelp => f.write_str("NOHELP"),
            Command::Status => f.write_str("STATUS"),
            Command::W2 => f.write_str("W2"),
            Command::Speed(p) => write!(f, "SPEED {p}"),
            Command::Joint { axis, delta } => write!(f, "JOINT {axis},{delta}"),
            Command::Point { name, pulses } => {
                write!(f, "POINT {name}")?;
                for p in pulses {
                    write!(f, ",{p}")?;
                }
                Ok(())
            }
            Command::Move(name) => write!(f, "MOVE {name}"),
            Command::Ready => f.write_str("READY"),
            Command::Home => f.write_str("HOME"),
            Command::Limp => f.write_str("LIMP"),
            Command::Nolimp => f.write_str("NOLIMP"),
            Command::Halt => f.write_str("HALT"),
        }
    }
}

impl Command {
    /// Whether the command starts motion.
    pub fn moves(&self) -> bool {
        matches!(
            self,
            Command::Joint { .. } | Command::Move(_) | Command::Ready | Command::Home
        )
    }

    /// The line as sent, without its CR, checked.
    pub fn line(&self) -> Result<String, EncodeError> {
        if let Command::Joint { delta, .. } = self
            && !delta.0.is_finite()
        {
            return Err(EncodeError::NotFinite(format!("JOINT {}", delta.0)));
        }
        let line = self.to_string().to_ascii_uppercase();
        if line.len() > MAX_LINE {
            return Err(EncodeError::TooLong {
                len: line.len(),
                line,
            });
        }
        if !line.bytes().all(|b| (0x20..0x7f).contains(&b)) {
            return Err(EncodeError::NotPrintable(line));
        }
        Ok(line)
    }

    /// The bytes to send: the line and its CR.
    pub fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        let mut bytes = self.line()?.into_bytes();
        bytes.push(b'\r');
        Ok(bytes)
    }

    /// Parses a typed line (case-insensitive; arguments separated by commas
    /// or spaces, as S4's `JOINT 6 +90` is).
    pub fn parse(line: &str) -> Result<Self, ParseCommandError> {
        let err = |message: &str| ParseCommandError {
            line: line.to_string(),
            message: message.to_string(),
        };
        let upper = line.trim().to_ascii_uppercase();
        let (word, rest) = upper.split_once(' ').unwrap_or((upper.as_str(), ""));
        let args: Vec<&str> = rest
            .split([',', ' '])
            .map(str::trim)
            .filter(|a| !a.is_empty())
            .collect();
        let none = |c: Command| {
            if args.is_empty() {
                Ok(c)
            } else {
                Err(err("takes no arguments"))
            }
        };
        let point = |a: &str| {
            a.strip_prefix('#')
                .and_then(PointName::new)
                .ok_or_else(|| err("expected a precision point such as #WP001"))
        };
        match word {
            "" => Ok(Command::Empty),
            "NOHELP" => none(Command::Nohelp),
            "STATUS" => none(Command::Status),
            "W2" => none(Command::W2),
            "READY" => none(Command::Ready),
            "HOME" => none(Command::Home),
            "LIMP" => none(Command::Limp),
            "NOLIMP" => none(Command::Nolimp),
            "HALT" => none(Command::Halt),
            "SPEED" => match args.as_slice() {
                [v] => v
                    .trim_start_matches('+')
                    .parse::<u8>()
                    .ok()
                    .and_then(Percent::new)
                    .map(Command::Speed)
                    .ok_or_else(|| err("speed must be 1 to 100")),
                _ => Err(err("expected SPEED <1..100>")),
            },
            "JOINT" => match args.as_slice() {
                [axis, delta] => {
                    let axis = axis.parse::<u8>().map_err(|_| err("bad axis number"))?;
                    let delta = delta
                        .parse::<f64>()
                        .ok()
                        .filter(|d| d.is_finite())
                        .ok_or_else(|| err("bad number of degrees"))?;
                    Ok(Command::Joint {
                        axis,
                        delta: Degrees(delta),
                    })
                }
                _ => Err(err("expected JOINT <axis>,<degrees>")),
            },
            "POINT" => {
                let (name, values) = args
                    .split_first()
                    .ok_or_else(|| err("expected a point name"))?;
                let pulses = values
                    .iter()
                    .map(|v| {
                        v.trim_start_matches('+')
                            .parse::<i64>()
                            .map(Pulses)
                            .map_err(|_| err("pulses must be integers"))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(Command::Point {
                    name: point(name)?,
                    pulses,
                })
            }
            "MOVE" => match args.as_slice() {
                [name] => Ok(Command::Move(point(name)?)),
                _ => Err(err("expected MOVE #<point>")),
            },
            _ => Err(err("unknown command")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> PointName {
        PointName::new(s).unwrap()
    }

    #[test]
    fn wire_forms() {
        let cases = [
            (Command::Empty, ""),
            (Command::Speed(Percent::new(20).unwrap()), "SPEED 20"),
            (
                Command::Joint {
                    axis: 2,
                    delta: Degrees(12.5),
                },
                "JOINT 2,+12.500",
            ),
            (
                Command::Point {
                    name: name("wp1"),
                    pulses: vec![Pulses(-114), Pulses(35000), Pulses(0)],
                },
                "POINT #WP1,-114,+35000,+0",
            ),
            (Command::Move(name("WP1")), "MOVE #WP1"),
        ];
        for (c, text) in cases {
            assert_eq!(c.line().unwrap(), text);
            assert_eq!(c.encode().unwrap(), format!("{text}\r").into_bytes());
            assert_eq!(Command::parse(text).unwrap(), c, "{text}");
        }
        assert_eq!(
            Command::parse("joint 6 +90").unwrap(),
            Command::Joint {
                axis: 6,
                delta: Degrees(90.0)
            }
        );
    }

    #[test]
    fn refuses_what_cannot_be_sent() {
        let long = Command::Point {
            name: name("WP1"),
            pulses: vec![Pulses(i64::MIN); 8],
        };
        assert!(matches!(long.line(), Err(EncodeError::TooLong { .. })));
        let nan = Command::Joint {
            axis: 1,
            delta: Degrees(f64::NAN),
        };
        assert!(matches!(nan.line(), Err(EncodeError::NotFinite(_))));
        assert!(PointName::new("1AB").is_none());
        assert!(PointName::new("ABCDEFGH").is_none());
        assert!(PointName::new("A\u{1a}").is_none());
        for bad in ["SPEED 0", "SPEED 101", "MOVE WP1", "FLY", "W2 3", "JOINT 1"] {
            assert!(Command::parse(bad).is_err(), "{bad}");
        }
    }
}
