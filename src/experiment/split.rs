//! The pairs an evaluation fits on and scores on, for each protocol: (a) a
//! seeded random split of one dataset, (b) all of one dataset against all of
//! an independent one, or a validation split of the training part (random
//! pairs or whole trajectory segments) for tuning without the test set.

use std::path::Path;

use crate::config::Config;
use crate::dataset::Dataset;
use crate::error::BadInput;
use crate::learn::Points;
use crate::learn::features::{FeatureSet, Source};
use crate::learn::setup::{split, split_pairs, split_segments, split_sizes};

use super::data::dataset_features;

/// Which pairs of the training part are held out to validate on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validation {
    /// A seeded choice of random pairs.
    RandomPairs,
    /// Whole trajectory segments (runs of `dataset.frames_per_configuration`
    /// consecutive pairs), so validation inputs lie away from the training
    /// trajectories: a proxy for protocol (b).
    Segments,
}

/// One side of a split: a dataset, its features, and the pairs used.
pub struct Part {
    pub dataset: Dataset,
    pub features: FeatureSet,
    pub pairs: Vec<usize>,
}

/// Training and test inputs of one protocol.
pub struct Split {
    pub train: Part,
    pub test: Part,
    /// The protocol in words, for the report.
    pub protocol: String,
}

/// The split of `dataset` (and `test_dataset`, for protocol b).
pub fn make_split(
    cfg: &Config,
    dataset: &Path,
    test_dataset: Option<&Path>,
    validation: Option<Validation>,
    source: Source,
) -> anyhow::Result<Split> {
    let (ds, set) = dataset_features(cfg, dataset, source)?;
    let front = match source {
        Source::Frames => format!("{:?} over the frames", cfg.vision.subtractor).to_lowercase(),
        Source::Masks => "ground-truth masks".into(),
    };
    let part = |dataset: &Dataset, features: &FeatureSet, pairs: Vec<usize>| Part {
        dataset: dataset.clone(),
        features: features.clone(),
        pairs,
    };
    if let Some(dir2) = test_dataset {
        let (ds2, set2) = dataset_features(cfg, dir2, source)?;
        let protocol = format!(
            "(b) train on all {} pairs of {}, test on all {} pairs of {}; features: {front}",
            ds.len(),
            dataset.display(),
            ds2.len(),
            dir2.display()
        );
        return Ok(Split {
            train: part(&ds, &set, (0..ds.len()).collect()),
            test: part(&ds2, &set2, (0..ds2.len()).collect()),
            protocol,
        });
    }
    let (n_train, n_test) = split_sizes(cfg, ds.len());
    if n_train < 2 || n_test == 0 {
        return Err(BadInput(format!(
            "dataset {} has only {} pairs: too few to split",
            dataset.display(),
            ds.len()
        ))
        .into());
    }
    let (train, test) = split(ds.len(), n_train, n_test, cfg.seeds.learn_split);
    let Some(validation) = validation else {
        let protocol = format!(
            "(a) seeded random split of {}: {} train / {} test; features: {front}",
            dataset.display(),
            train.len(),
            test.len()
        );
        return Ok(Split {
            train: part(&ds, &set, train),
            test: part(&ds, &set, test),
            protocol,
        });
    };
    let seed = cfg.seeds.learn_split ^ 0x5eed;
    let fraction = cfg.learn.validation_fraction;
    let (fit, val, kind) = match validation {
        Validation::Segments => {
            let len = cfg.dataset.frames_per_configuration as usize;
            let (fit, val) = split_segments(&train, len, fraction, seed);
            (fit, val, format!("by {len}-pair trajectory segments"))
        }
        Validation::RandomPairs => {
            let (fit, val) = split_pairs(&train, fraction, seed);
            (fit, val, "of random pairs".into())
        }
    };
    if fit.len() < 2 || val.is_empty() {
        return Err(BadInput(format!(
            "dataset {}: a validation split of {} training pairs leaves {} to fit and {} to validate",
            dataset.display(),
            train.len(),
            fit.len(),
            val.len()
        ))
        .into());
    }
    let protocol = format!(
        "validation: {} / {} seeded split {kind} of the {} training pairs of {} (test pairs unused); features: {front}",
        fit.len(),
        val.len(),
        train.len(),
        dataset.display()
    );
    Ok(Split {
        train: part(&ds, &set, fit),
        test: part(&ds, &set, val),
        protocol,
    })
}

/// The test pairs of `ds` held out of the model whose training
/// configurations are `nodes`, in dataset order: protocol (a)'s seeded
/// split with the configuration stored in the model, the split `visroad
/// train` made and `visroad eval --model` scores on, so index `k` here is
/// test point `k` of eval's plots. The split's training part is checked
/// against `nodes`: a model trained on another dataset or with other sizes
/// (`train --train N --test M`, which the stored configuration does not
/// record) is refused rather than answered with the wrong pairs.
pub fn model_test_pairs(
    cfg: &Config,
    ds: &Dataset,
    nodes: &Points,
) -> Result<Vec<usize>, BadInput> {
    let (n_train, n_test) = split_sizes(cfg, ds.len());
    let (train, test) = split(ds.len(), n_train, n_test, cfg.seeds.learn_split);
    let same = train.len() == nodes.len()
        && train
            .iter()
            .zip(nodes.rows())
            .all(|(&k, q)| ds.angles(k) == q);
    if !same {
        return Err(BadInput(format!(
            "dataset {} ({} pairs) is not split as the model was trained: the model's stored \
             configuration gives {n_train} training pairs (seeds.learn_split = {}) and they are \
             not its {} training configurations; give the dataset it was trained on, with the \
             default split (not `train --train N --test M`)",
            ds.root().display(),
            ds.len(),
            cfg.seeds.learn_split,
            nodes.len()
        )));
    }
    Ok(test)
}
