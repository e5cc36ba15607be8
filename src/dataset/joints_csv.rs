//! `joints.csv`: one row per frame pair, `index,j0_deg,...`, parsed strictly
//! (every row numbered in errors) and written with a fixed precision so the
//! same labels give the same bytes.

use std::fmt::Write as _;
use std::path::Path;

use super::DatasetError;

/// Parsed labels: frame indices and their learned-joint angles (degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    pub indices: Vec<u64>,
    pub angles: Vec<Vec<f64>>,
}

/// The header for `n` learned joints.
pub fn header(n: usize) -> String {
    let mut h = String::from("index");
    for k in 0..n {
        write!(h, ",j{k}_deg").unwrap();
    }
    h
}

/// Parses `text` (from `path`, for messages), expecting one angle column
/// per entry of `bounds`, each angle within its `[min, max]` degrees
/// ([`crate::kinematics::ArmConfig::file_angle_bounds`]).
pub fn parse(path: &Path, text: &str, bounds: &[[f64; 2]]) -> Result<Labels, DatasetError> {
    let n_joints = bounds.len();
    let err = |line: usize, message: String| DatasetError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, head)) = lines.next() else {
        return Err(err(
            1,
            format!("empty file; expected the header `{}`", header(n_joints)),
        ));
    };
    let cols: Vec<&str> = head.split(',').map(str::trim).collect();
    if cols.first() != Some(&"index") || cols.len() < 2 {
        return Err(err(
            1,
            format!("header `{head}`: expected `{}`", header(n_joints)),
        ));
    }
    for (k, c) in cols[1..].iter().enumerate() {
        if *c != format!("j{k}_deg") {
            return Err(err(
                1,
                format!("header column {} is `{c}`, expected `j{k}_deg`", k + 2),
            ));
        }
    }
    if cols.len() - 1 != n_joints {
        return Err(err(
            1,
            format!(
                "the dataset has {} learned joints, but the config learns {n_joints}",
                cols.len() - 1
            ),
        ));
    }
    let mut labels = Labels {
        indices: Vec::new(),
        angles: Vec::new(),
    };
    let mut seen = std::collections::HashMap::new();
    for (i, line) in lines {
        let row = i + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(err(
                row,
                format!("{} fields, expected {}", fields.len(), cols.len()),
            ));
        }
        let index: u64 = fields[0].parse().map_err(|_| {
            err(
                row,
                format!("index `{}` is not a non-negative integer", fields[0]),
            )
        })?;
        if index > 999_999 {
            return Err(err(
                row,
                format!("index {index} does not fit the 6-digit file names"),
            ));
        }
        if let Some(first) = seen.insert(index, row) {
            return Err(err(
                row,
                format!("duplicate index {index} (first on line {first})"),
            ));
        }
        let mut angles = Vec::with_capacity(n_joints);
        for (k, f) in fields[1..].iter().enumerate() {
            let v: f64 = f
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| err(row, format!("j{k}_deg `{f}` is not a number of degrees")))?;
            let [lo, hi] = bounds[k];
            if !(lo..=hi).contains(&v) {
                return Err(err(
                    row,
                    format!(
                        "j{k}_deg `{f}` lies outside [{lo}, {hi}] degrees (the joint's limits with a {} degree margin)",
                        crate::kinematics::FILE_ANGLE_MARGIN_DEG
                    ),
                ));
            }
            angles.push(v);
        }
        labels.indices.push(index);
        labels.angles.push(angles);
    }
    if labels.indices.is_empty() {
        return Err(err(1, "no rows after the header".into()));
    }
    Ok(labels)
}

/// Formats labels as the file's text.
pub fn format(labels: &Labels) -> String {
    let n = labels.angles.first().map_or(0, Vec::len);
    let mut out = header(n);
    out.push('\n');
    for (idx, row) in labels.indices.iter().zip(&labels.angles) {
        write!(out, "{idx}").unwrap();
        for a in row {
            write!(out, ",{a:.6}").unwrap();
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Labels, DatasetError> {
        parse(Path::new("j.csv"), text, &[[-180.0, 180.0]; 3])
    }

    #[test]
    fn round_trip() {
        let l = Labels {
            indices: vec![0, 1, 7],
            angles: vec![
                vec![1.5, -2.0, 3.25],
                vec![0.0, 0.0, 0.0],
                vec![-10.0, 20.0, 30.0],
            ],
        };
        assert_eq!(p(&format(&l)).unwrap(), l);
    }

    #[test]
    fn errors_name_the_row() {
        let e = p("index,j0_deg,j1_deg,j2_deg\n0,1,2,3\n1,1,x,3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("j.csv:3") && e.contains("j1_deg `x`"), "{e}");
        let e = p("index,j0_deg,j1_deg,j2_deg\n0,1,2,3\n0,1,2,3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("j.csv:3") && e.contains("duplicate index 0"),
            "{e}"
        );
        let e = p("index,j0_deg,j1_deg,j2_deg\n0,1,2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("3 fields, expected 4"), "{e}");
        let e = p("index,j0_deg,j1_deg,j2_deg\n-1,1,2,3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a non-negative integer"), "{e}");
        let e = p("index,j0_deg,j1_deg\n0,1,2\n").unwrap_err().to_string();
        assert!(
            e.contains("2 learned joints") && e.contains("learns 3"),
            "{e}"
        );
        let e = p("idx,a,b,c\n").unwrap_err().to_string();
        assert!(e.contains("header"), "{e}");
        assert!(p("").is_err());
        assert!(p("index,j0_deg,j1_deg,j2_deg\n0,1,2,inf\n").is_err());
        let e = p("index,j0_deg,j1_deg,j2_deg\n0,1,2,3\n1,1e200,2,3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("j.csv:3") && e.contains("j0_deg `1e200` lies outside [-180, 180]"),
            "{e}"
        );
    }
}
