//! `STATUS`: version, speed, error and per-axis LOCK/DONE/LIMP/HOMED rows,
//! read by their labels (never by offsets), and printed back in the
//! captured layout for the simulated controller.

use super::number::{format_decimal, parse_fixed_decimal, parse_signed_int};
use super::reply::ErrorLine;

/// One `STATUS` reading.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// `2.60` from `RAPL-II Version 2.60     G3000 Robot`.
    pub version: String,
    /// `G3000 Robot`.
    pub robot: String,
    pub last_error: Option<ErrorLine>,
    pub speed_percent: i64,
    pub max_linear_speed: Option<f64>,
    /// Lines under `CURRENT PROGRAM EXECUTING:`.
    pub program: Vec<String>,
    pub joint_limit_check: Option<bool>,
    /// `CONTROLLER IS [NOT] HOMED`.
    pub controller_homed: Option<bool>,
    /// The line under `TOOL TRANSFORM`, verbatim.
    pub tool_transform: Option<String>,
    pub gripper: Option<String>,
    pub lock: Vec<bool>,
    pub done: Vec<bool>,
    pub limp: Vec<bool>,
    pub homed: Vec<bool>,
    pub requested_config: Option<String>,
    pub current_config: Option<String>,
    pub manual_mode: Option<bool>,
    /// `METRIC UNITS.` or whatever stands in its place.
    pub units: Option<String>,
    /// Lines no label matched, kept in order.
    pub other: Vec<String>,
}

/// Why a `STATUS` reply could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatusError {
    #[error("STATUS: no `{0}` line")]
    Missing(&'static str),
    #[error("STATUS: `{line}`: {message}")]
    Bad { line: String, message: String },
}

const VERSION: &str = "RAPL-II VERSION ";
const ROW_WIDTH: usize = 13;

fn after<'a>(line: &'a str, upper: &str, label: &str) -> Option<&'a str> {
    upper.starts_with(label).then(|| line[label.len()..].trim())
}

fn flags(line: &str, rest: &str, axes: usize) -> Result<Vec<bool>, StatusError> {
    let v: Vec<bool> = rest
        .split_whitespace()
        .map(|t| match t {
            "Y" | "y" => Ok(true),
            "N" | "n" => Ok(false),
            _ => Err(StatusError::Bad {
                line: line.to_string(),
                message: format!("`{t}` is not Y or N"),
            }),
        })
        .collect::<Result<_, _>>()?;
    if v.len() != axes {
        return Err(StatusError::Bad {
            line: line.to_string(),
            message: format!("{} flags for {axes} axes", v.len()),
        });
    }
    Ok(v)
}

fn bad(line: &str, message: impl Into<String>) -> StatusError {
    StatusError::Bad {
        line: line.to_string(),
        message: message.into(),
    }
}

impl Status {
    /// Reads the output lines of a `STATUS` reply (after the echo).
    pub fn parse<S: AsRef<str>>(lines: &[S]) -> Result<Self, StatusError> {
        let mut s = Status {
            version: String::new(),
            robot: String::new(),
            last_error: None,
            speed_percent: 0,
            max_linear_speed: None,
            program: Vec::new(),
            joint_limit_check: None,
            controller_homed: None,
            tool_transform: None,
            gripper: None,
            lock: Vec::new(),
            done: Vec::new(),
            limp: Vec::new(),
            homed: Vec::new(),
            requested_config: None,
            current_config: None,
            manual_mode: None,
            units: None,
            other: Vec::new(),
        };
        let (mut have_version, mut have_speed) = (false, false);
        let mut axes: Option<usize> = None;
        // The line after a bare label belongs to it.
        let mut under: Option<&'static str> = None;
        for line in lines {
            let line = line.as_ref().trim_end();
            let upper = line.to_ascii_uppercase();
            let row = |label: &str| -> Option<&str> {
                let rest = after(line, &upper, label)?;
                (upper.len() == label.len() || upper.as_bytes()[label.len()] == b' ')
                    .then_some(rest)
            };
            if let Some(rest) = after(line, &upper, VERSION) {
                let (ver, robot) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
                s.version = ver.to_string();
                s.robot = robot.trim().to_string();
                have_version = true;
            } else if let Some(rest) = after(line, &upper, "LAST ERROR CODE:") {
                s.last_error = ErrorLine::parse(rest).filter(|e| e.code != 0);
            } else if let Some(rest) = after(line, &upper, "SPEED (% OF FULL) :") {
                s.speed_percent = parse_signed_int(rest)
                    .ok_or_else(|| bad(line, "speed is not a signed integer"))?;
                have_speed = true;
            } else if let Some(rest) = after(line, &upper, "MAX LINEAR SPEED:") {
                s.max_linear_speed = Some(
                    parse_fixed_decimal(rest, None, 4).ok_or_else(|| bad(line, "not a number"))?,
                );
            } else if upper.starts_with("CURRENT PROGRAM EXECUTING:") {
                under = Some("program");
                continue;
            } else if upper.starts_with("TOOL TRANSFORM") {
                under = Some("tool");
                continue;
            } else if let Some(rest) = after(line, &upper, "JOINT LIMIT CHECK IS") {
                s.joint_limit_check = Some(rest.eq_ignore_ascii_case("ON"));
            } else if upper == "CONTROLLER IS NOT HOMED" {
                s.controller_homed = Some(false);
            } else if upper == "CONTROLLER IS HOMED" {
                s.controller_homed = Some(true);
            } else if let Some(rest) = after(line, &upper, "GRIPPER TYPE:") {
                s.gripper = Some(rest.to_string());
            } else if let Some(rest) = row("AXIS#") {
                let n = rest.split_whitespace().count();
                if n == 0 {
                    return Err(bad(line, "no axis numbers"));
                }
                axes = Some(n);
            } else if let Some(rest) = row("LOCK") {
                s.lock = flags(line, rest, axes.ok_or(StatusError::Missing("AXIS#"))?)?;
            } else if let Some(rest) = row("DONE") {
                s.done = flags(line, rest, axes.ok_or(StatusError::Missing("AXIS#"))?)?;
            } else if let Some(rest) = row("LIMP") {
                s.limp = flags(line, rest, axes.ok_or(StatusError::Missing("AXIS#"))?)?;
            } else if let Some(rest) = row("HOMED") {
                s.homed = flags(line, rest, axes.ok_or(StatusError::Missing("AXIS#"))?)?;
            } else if let Some(rest) = after(line, &upper, "REQUESTED ROBOT CONFIG :") {
                s.requested_config = Some(rest.to_string());
            } else if let Some(rest) = after(line, &upper, "CURRENT ROBOT CONFIG :") {
                s.current_config = Some(rest.to_string());
            } else if let Some(rest) = after(line, &upper, "MANUAL MODE STATUS IS") {
                s.manual_mode = Some(rest.eq_ignore_ascii_case("ON"));
            } else if upper.ends_with("UNITS.") {
                s.units = Some(line.trim().to_string());
            } else {
                match under {
                    Some("program") => {
                        s.program.push(line.to_string());
                        continue;
                    }
                    Some("tool") => s.tool_transform = Some(line.to_string()),
                    _ => s.other.push(line.to_string()),
                }
            }
            under = None;
        }
        if !have_version {
            return Err(StatusError::Missing("RAPL-II Version"));
        }
        if !have_speed {
            return Err(StatusError::Missing("SPEED (% OF FULL) :"));
        }
        for (v, name) in [(&s.done, "DONE"), (&s.limp, "LIMP"), (&s.homed, "HOMED")] {
            if v.is_empty() {
                return Err(StatusError::Missing(name));
            }
        }
        Ok(s)
    }

    /// Number of axes the rows describe.
    pub fn axes(&self) -> usize {
        self.done.len()
    }

    /// Homed: every axis's HOMED flag set and no `CONTROLLER IS NOT HOMED`.
    pub fn is_homed(&self) -> bool {
        self.controller_homed != Some(false) && self.homed.iter().all(|&h| h)
    }

    /// Limp (unpowered): any axis's LIMP flag set.
    pub fn is_limp(&self) -> bool {
        self.limp.iter().any(|&l| l)
    }

    /// Every axis's DONE flag set: no motion in progress.
    pub fn all_done(&self) -> bool {
        self.done.iter().all(|&d| d)
    }

    /// The reply's output lines in the captured layout.
    pub fn lines(&self) -> Vec<String> {
        let yn = |v: &[bool]| {
            v.iter()
                .map(|&b| if b { "Y" } else { "N" })
                .collect::<Vec<_>>()
                .join(" ")
        };
        let on_off = |b: bool| if b { "ON" } else { "OFF" };
        let (code, text) = crate::fixtures::errors::NONE;
        let none = ErrorLine {
            code,
            text: text.to_string(),
        };
        let mut out = vec![
            format!("RAPL-II Version {}     {}", self.version, self.robot),
            format!(
                "LAST ERROR CODE: {}",
                self.last_error.as_ref().unwrap_or(&none)
            ),
            format!(
                "SPEED (% OF FULL) : {:>6}",
                format!("{:+}", self.speed_percent)
            ),
        ];
        if let Some(v) = self.max_linear_speed {
            out.push(format!("MAX LINEAR SPEED: {}", format_decimal(v, 3, 4)));
        }
        out.push("CURRENT PROGRAM EXECUTING:".to_string());
        out.extend(self.program.iter().cloned());
        if let Some(b) = self.joint_limit_check {
            out.push(format!("JOINT LIMIT CHECK IS {}", on_off(b)));
        }
        match self.controller_homed {
            Some(true) => out.push("CONTROLLER IS HOMED".to_string()),
            Some(false) => out.push("CONTROLLER IS NOT HOMED".to_string()),
            None => {}
        }
        if let Some(t) = &self.tool_transform {
            out.push("TOOL TRANSFORM".to_string());
            out.push(t.clone());
        }
        if let Some(g) = &self.gripper {
            out.push(format!("GRIPPER TYPE:  {g}"));
        }
        let numbers: Vec<String> = (1..=self.axes()).map(|k| k.to_string()).collect();
        out.push(format!("{:<ROW_WIDTH$}{}", "AXIS#", numbers.join(" ")));
        for (label, v) in [
            ("LOCK", &self.lock),
            ("DONE", &self.done),
            ("LIMP", &self.limp),
            ("HOMED", &self.homed),
        ] {
            if !v.is_empty() {
                out.push(format!("{label:<ROW_WIDTH$}{}", yn(v)));
            }
        }
        if let Some(c) = &self.requested_config {
            out.push(format!("REQUESTED ROBOT CONFIG : {c}"));
        }
        if let Some(c) = &self.current_config {
            out.push(format!("CURRENT ROBOT CONFIG : {c}"));
        }
        if let Some(m) = self.manual_mode {
            out.push(format!("MANUAL MODE STATUS IS {}", on_off(m)));
        }
        out.extend(self.units.iter().cloned());
        out.extend(self.other.iter().cloned());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> Vec<String> {
        crate::fixtures::STATUS_G3000
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn missing_and_malformed_rows_are_named() {
        let mut f = fixture();
        f.retain(|l| !l.starts_with("DONE"));
        assert_eq!(Status::parse(&f), Err(StatusError::Missing("DONE")));
        let mut f = fixture();
        f[13] = "DONE         Y Y Y Y Y".into();
        let e = Status::parse(&f).unwrap_err().to_string();
        assert!(e.contains("5 flags for 6 axes"), "{e}");
        let mut f = fixture();
        f[14] = "LIMP         Y Y Q Y Y Y".into();
        assert!(
            Status::parse(&f)
                .unwrap_err()
                .to_string()
                .contains("`Q` is not Y or N")
        );
        let mut f = fixture();
        f[2] = "SPEED (% OF FULL) :    50".into();
        assert!(Status::parse(&f).is_err());
    }

    #[test]
    fn flags_and_helpers() {
        let s = Status::parse(&fixture()).unwrap();
        assert!(!s.is_homed() && s.is_limp() && s.all_done());
        let mut t = s.clone();
        t.homed = vec![true; 6];
        t.controller_homed = Some(true);
        t.limp = vec![false; 6];
        assert!(t.is_homed() && !t.is_limp());
        assert_eq!(Status::parse(&t.lines()).unwrap(), t);
    }
}
