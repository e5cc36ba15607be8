//! What training and evaluation share: the features of a dataset (through
//! the feature cache, reporting progress to the installed observer), the
//! angles and basis projection of a split, and a stage timer for the
//! per-stage timings the commands print.

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;

use crate::config::Config;
use crate::dataset::Dataset;
use crate::learn::features::{self, FeatureSet, Source};
use crate::learn::progress;
use crate::learn::{Basis, Points};

/// Opens `dir` and computes (or reads cached) features of all its pairs.
pub fn dataset_features(
    cfg: &Config,
    dir: &Path,
    source: Source,
) -> anyhow::Result<(Dataset, FeatureSet)> {
    let ds =
        Dataset::open(dir, cfg).with_context(|| format!("opening dataset {}", dir.display()))?;
    let what = match source {
        Source::Frames => "front end",
        Source::Masks => "masks",
    };
    let task = progress::start(what, ds.len() as u64);
    let report = |k: usize| {
        if let Some(t) = &task {
            t.set(k as u64, what);
        }
    };
    let got = features::cached(cfg, &ds, source, &report);
    if let Some(t) = &task {
        t.finish();
    }
    let (set, hit) = got.with_context(|| format!("computing features of {}", dir.display()))?;
    if hit {
        tracing::info!(dataset = %dir.display(), "features read from the cache");
    }
    Ok((ds, set))
}

/// Learned-joint angles of pairs `idx` (N × joints).
pub fn angles(ds: &Dataset, idx: &[usize]) -> Points {
    Points::from_rows(
        &idx.iter()
            .map(|&k| ds.angles(k).to_vec())
            .collect::<Vec<_>>(),
    )
}

/// Basis coordinates of pairs `idx`.
pub fn project(basis: &Basis, set: &FeatureSet, idx: &[usize]) -> anyhow::Result<Points> {
    Ok(basis.project_all(&set.select_rows(idx), idx.len())?)
}

/// Wall time of named stages, printed at the end of a command.
#[derive(Debug, Default)]
pub struct Stages {
    done: Vec<(String, f64)>,
}

impl Stages {
    /// Runs `f` as stage `name`.
    pub fn run<T>(
        &mut self,
        name: &str,
        f: impl FnOnce() -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        let t = Instant::now();
        let v = f()?;
        self.done
            .push((name.to_string(), t.elapsed().as_secs_f64()));
        Ok(v)
    }

    /// "front end 12.3 s, basis 4.5 s, …"
    pub fn summary(&self) -> String {
        self.done
            .iter()
            .map(|(n, s)| format!("{n} {s:.2} s"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
