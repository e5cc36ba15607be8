//! The waypoint file of `visroad arm stream`: a header
//! `j0_deg,j1_deg,...` (one column per learned joint), one row per
//! waypoint, angles in degrees. Errors name the file and line.

use std::path::Path;

use super::exit::BadInput;

/// Learned-joint angles per waypoint, in file order.
pub fn parse(path: &Path, text: &str, n_joints: usize) -> Result<Vec<Vec<f64>>, BadInput> {
    let err = |line: usize, msg: String| BadInput(format!("{}:{line}: {msg}", path.display()));
    let header: Vec<String> = (0..n_joints).map(|k| format!("j{k}_deg")).collect();
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, head)) = lines.next() else {
        return Err(err(
            1,
            format!("empty file; expected the header `{}`", header.join(",")),
        ));
    };
    let cols: Vec<&str> = head.split(',').map(str::trim).collect();
    if cols != header {
        return Err(err(
            1,
            format!(
                "header `{head}`: expected `{}` (one column per learned joint)",
                header.join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != n_joints {
            return Err(err(
                i + 1,
                format!("{} fields, expected {n_joints}", fields.len()),
            ));
        }
        let row = fields
            .iter()
            .enumerate()
            .map(|(k, f)| {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(i + 1, format!("j{k}_deg `{f}` is not a number of degrees")))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(err(1, "no waypoints after the header".into()));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Vec<Vec<f64>>, String> {
        parse(Path::new("w.csv"), text, 3).map_err(|e| e.0)
    }

    #[test]
    fn reads_rows_and_names_bad_ones() {
        assert_eq!(
            p("j0_deg,j1_deg,j2_deg\n1,2,3\n\n-4.5, 0 ,6\n").unwrap(),
            vec![vec![1.0, 2.0, 3.0], vec![-4.5, 0.0, 6.0]]
        );
        let e = p("j0_deg,j1_deg,j2_deg\n1,2,3\n1,x,3\n").unwrap_err();
        assert!(e.contains("w.csv:3") && e.contains("j1_deg `x`"), "{e}");
        let e = p("j0_deg,j1_deg\n1,2\n").unwrap_err();
        assert!(
            e.contains("w.csv:1") && e.contains("j0_deg,j1_deg,j2_deg"),
            "{e}"
        );
        assert!(
            p("j0_deg,j1_deg,j2_deg\n1,2\n")
                .unwrap_err()
                .contains("2 fields")
        );
        assert!(
            p("j0_deg,j1_deg,j2_deg\n")
                .unwrap_err()
                .contains("no waypoints")
        );
        assert!(p("").is_err());
        assert!(p("j0_deg,j1_deg,j2_deg\n1,2,NaN\n").is_err());
    }
}
