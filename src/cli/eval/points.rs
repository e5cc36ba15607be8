//! `eval --points DIR`: per test pair, what each method did, as CSV — for
//! finding which pairs carry the large errors and why. `points_<method>.csv`:
//! the pair's index in its dataset, true and predicted angles, σ, the
//! training pair nearest to it in the method's input coordinates (index and
//! distance) and its latent point; `train_<method>.csv`: each training pair's
//! index, angles and training latent point (methods with a latent space).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;

use visroad::experiment::Scored;
use visroad::learn::{Points, sq_dist};

fn header(out: &mut String, first: &str, groups: &[(&str, usize)]) {
    out.push_str(first);
    for (name, n) in groups {
        if *n == 1 {
            let _ = write!(out, ",{name}");
        } else {
            for j in 0..*n {
                let _ = write!(out, ",{name}{j}");
            }
        }
    }
    out.push('\n');
}

fn row(out: &mut String, first: usize, groups: &[&[f64]]) {
    let _ = write!(out, "{first}");
    for g in groups {
        for v in *g {
            let _ = write!(out, ",{v}");
        }
    }
    out.push('\n');
}

/// Writes `points_<name>.csv` (and `train_<name>.csv` when the method has a
/// training latent) into `dir`; `train_y` are the training pairs' basis
/// coordinates, `train_idx`/`test_idx` the pairs' indices in their datasets.
#[allow(clippy::too_many_arguments)]
pub fn write(
    dir: &Path,
    name: &str,
    s: &Scored,
    test_idx: &[usize],
    train_y: &Points,
    train_idx: &[usize],
    train_angles: &Points,
    train_latent: Option<&Points>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let joints = s.truth.first().map_or(0, Vec::len);
    let q = s.latent.first().map_or(0, Vec::len);
    let mut out = String::new();
    header(
        &mut out,
        "pair",
        &[
            ("true", joints),
            ("pred", joints),
            ("sigma", joints),
            ("nearest_pair", 1),
            ("nearest_dist", 1),
            ("x", q),
        ],
    );
    for (k, &pair) in test_idx.iter().enumerate() {
        let y = &s.input[k];
        let (near, d2) = train_y
            .rows()
            .map(|r| sq_dist(&r[..y.len().min(r.len())], y))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::NAN));
        row(
            &mut out,
            pair,
            &[
                &s.truth[k],
                &s.pred[k],
                &s.sigma[k],
                &[train_idx.get(near).copied().unwrap_or(0) as f64],
                &[d2.sqrt()],
                &s.latent[k],
            ],
        );
    }
    let path = dir.join(format!("points_{name}.csv"));
    std::fs::write(&path, out).with_context(|| format!("writing {}", path.display()))?;
    if let Some(x) = train_latent {
        let mut out = String::new();
        header(&mut out, "pair", &[("angle", joints), ("x", x.dim())]);
        for (i, &pair) in train_idx.iter().enumerate() {
            row(&mut out, pair, &[train_angles.row(i), x.row(i)]);
        }
        let path = dir.join(format!("train_{name}.csv"));
        std::fs::write(&path, out).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
