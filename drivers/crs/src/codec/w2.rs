//! `W2`, the actual position: encoder pulses, joint angles (degrees) and
//! world coordinates, read by their row labels. Rows hold five columns;
//! axes 6 to 8 wrap onto unlabelled continuation lines (`AX#1/6`).

use super::number::{format_decimal, parse_fixed_decimal, parse_fixed_int};

/// One `W2` reading.
#[derive(Debug, Clone, PartialEq)]
pub struct W2 {
    pub pulses: Vec<i64>,
    pub joints_deg: Vec<f64>,
    /// X, Y, Z (mm) and three rotations (degrees), as printed.
    pub world: Vec<f64>,
}

/// Why a `W2` reply could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum W2Error {
    #[error("W2: `{field}` in the {row} row is not a number of the form {shape}")]
    Number {
        row: &'static str,
        field: String,
        shape: &'static str,
    },
    #[error("W2: unexpected line `{0}`")]
    Line(String),
    #[error("W2: no {0} row")]
    Missing(&'static str),
    #[error("W2: {pulses} pulse columns but {joints} joint columns")]
    Columns { pulses: usize, joints: usize },
    #[error("W2: {0} axes is more than the 8 a RAPL-II row layout names")]
    TooMany(usize),
}

#[derive(Clone, Copy, PartialEq)]
enum Row {
    Pulses,
    Joints,
    World,
}

const PULSE_DIGITS: usize = 10;
const COLUMNS: usize = 5;
const PULSE_HEADER: &str = "NAME       AX#1/6      AX#2/7      AX#3/8      AX#4        AX#5";
const JOINT_HEADER: &str = "NAME       JT#1/6    JT#2/7    JT#3/8    JT#4      JT#5";

impl Row {
    fn name(self) -> &'static str {
        match self {
            Row::Pulses => "PULSES",
            Row::Joints => "JOINTS",
            Row::World => "WORLD",
        }
    }
}

impl W2 {
    /// Reads the output lines of a `W2` reply (after the echo).
    pub fn parse<S: AsRef<str>>(lines: &[S]) -> Result<Self, W2Error> {
        let mut w = W2 {
            pulses: Vec::new(),
            joints_deg: Vec::new(),
            world: Vec::new(),
        };
        let mut seen = [false; 3];
        let mut row: Option<Row> = None;
        for line in lines {
            let line = line.as_ref();
            let mut tokens = line.split_whitespace().peekable();
            let Some(&first) = tokens.peek() else {
                continue;
            };
            let upper = first.to_ascii_uppercase();
            let label = match upper.as_str() {
                "PULSES" => Some(Row::Pulses),
                "JOINTS" => Some(Row::Joints),
                "WORLD" => Some(Row::World),
                _ => None,
            };
            if let Some(r) = label {
                tokens.next();
                seen[r as usize] = true;
                row = Some(r);
            } else if upper == "NAME"
                || line
                    .trim()
                    .eq_ignore_ascii_case("CURRENT ACTUAL POSITION :")
            {
                row = None;
                continue;
            } else if !matches!(row, Some(Row::Pulses | Row::Joints))
                || !first.starts_with(['+', '-'])
            {
                return Err(W2Error::Line(line.to_string()));
            }
            let r = row.expect("set above");
            for t in tokens {
                w.push(r, t)?;
            }
        }
        for r in [Row::Pulses, Row::Joints, Row::World] {
            if !seen[r as usize] {
                return Err(W2Error::Missing(r.name()));
            }
        }
        if w.pulses.len() != w.joints_deg.len() || w.pulses.is_empty() {
            return Err(W2Error::Columns {
                pulses: w.pulses.len(),
                joints: w.joints_deg.len(),
            });
        }
        if w.pulses.len() > 8 {
            return Err(W2Error::TooMany(w.pulses.len()));
        }
        Ok(w)
    }

    fn push(&mut self, row: Row, t: &str) -> Result<(), W2Error> {
        let bad = |shape| W2Error::Number {
            row: row.name(),
            field: t.to_string(),
            shape,
        };
        match row {
            Row::Pulses => self
                .pulses
                .push(parse_fixed_int(t, PULSE_DIGITS).ok_or_else(|| bad("+0000000000"))?),
            Row::Joints => self
                .joints_deg
                .push(parse_fixed_decimal(t, Some(3), 4).ok_or_else(|| bad("+000.0000"))?),
            Row::World => self
                .world
                .push(parse_fixed_decimal(t, None, 4).ok_or_else(|| bad("+000.0000"))?),
        }
        Ok(())
    }

    /// The reply's output lines exactly as a RAPL-II controller prints them.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![String::new(), "CURRENT ACTUAL POSITION :".to_string()];
        out.push(PULSE_HEADER.to_string());
        let pulses: Vec<String> = self.pulses.iter().map(|p| format!("{p:+011}")).collect();
        wrapped("PULSES   ", &pulses, &mut out);
        out.push(JOINT_HEADER.to_string());
        let joints: Vec<String> = self
            .joints_deg
            .iter()
            .map(|j| format_decimal(*j, 3, 4))
            .collect();
        wrapped("JOINTS   ", &joints, &mut out);
        let world: Vec<String> = self
            .world
            .iter()
            .map(|v| format_decimal(*v, 3, 4))
            .collect();
        out.push(format!("WORLD     {}", world.join(" ")));
        out
    }
}

/// A labelled row of at most five columns, the rest on continuation lines.
fn wrapped(label: &str, fields: &[String], out: &mut Vec<String>) {
    let pad = " ".repeat(label.len());
    for (k, chunk) in fields.chunks(COLUMNS).enumerate() {
        let lead = if k == 0 { label } else { pad.as_str() };
        out.push(format!("{lead}{}", chunk.join(" ")));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_garbled_rows() {
        let good: Vec<String> = crate::fixtures::W2_G3000
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert!(W2::parse(&good).is_ok());
        let mut dropped = good.clone();
        dropped[6] = dropped[6].replacen("+000.0150", "+00.0150", 1);
        assert!(matches!(
            W2::parse(&dropped),
            Err(W2Error::Number { row: "JOINTS", .. })
        ));
        let mut short = good.clone();
        short.remove(4);
        assert!(matches!(
            W2::parse(&short),
            Err(W2Error::Columns {
                pulses: 5,
                joints: 6
            })
        ));
        let mut extra = good.clone();
        extra.insert(3, "SOMETHING ELSE".into());
        assert!(matches!(W2::parse(&extra), Err(W2Error::Line(_))));
        assert!(matches!(
            W2::parse(&good[..6]),
            Err(W2Error::Missing("JOINTS"))
        ));
    }
}
