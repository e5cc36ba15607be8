//! From the configuration to runnable experiments: the seeded train/test
//! (and validation) split, and each named method with its settings.

use clap::ValueEnum as _;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::LearnError;
use super::gp::GpSettings;
use super::gplvm::Gplvm;
use super::gplvm::shared::Sgplvm;
use super::hyper::HyperSettings;
use super::isomap::Isomap;
use super::knn::Knn;
use super::lle::Lle;
use super::method::{AnyMethod, Method, Pipeline};
use super::optim::LbfgsSettings;
use super::pca::Randomized;
use super::reducer::{AnyReducer, PcaReducer, ReducerKind};
use crate::config::Config;

/// Methods `eval --compare` knows.
pub const METHODS: &[&str] = &[
    "knn",
    "pca",
    "isomap",
    "lle",
    "gplvm-pca",
    "gplvm-lle",
    "gplvm-isomap",
    "sgplvm",
];

/// Train/test sizes for a dataset of `n` pairs: the configured sizes (the
/// report's 3645/675) when it holds their sum, else 84/16.
pub fn split_sizes(cfg: &Config, n: usize) -> (usize, usize) {
    let (tr, te) = (cfg.learn.train, cfg.learn.test);
    if n >= tr + te {
        (tr, te)
    } else {
        let train = (n as f64 * 0.84).round() as usize;
        (train, n - train)
    }
}

/// Seeded shuffle of `0..n`, cut into the first `n_train` and the next `n_test`
/// (each part sorted, so video order is kept inside it).
pub fn split(n: usize, n_train: usize, n_test: usize, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
    let mut train = idx[..n_train.min(n)].to_vec();
    let mut test = idx[n_train.min(n)..(n_train + n_test).min(n)].to_vec();
    train.sort_unstable();
    test.sort_unstable();
    (train, test)
}

/// A seeded validation split of `train` (pair indices) holding out
/// `fraction` of its pairs at random. Returns (fit, validation).
pub fn split_pairs(train: &[usize], fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let n_val = ((train.len() as f64) * fraction).round() as usize;
    let (a, b) = split(train.len(), train.len() - n_val, n_val, seed);
    (
        a.iter().map(|&i| train[i]).collect(),
        b.iter().map(|&i| train[i]).collect(),
    )
}

/// A validation split of `train` (pair indices, in any order) by whole
/// trajectory segments (pair `k` is in segment `k / segment_len`): a seeded
/// choice of segments, in a shuffled order, is held out until it holds
/// `fraction` of the pairs. Returns (fit, validation) in `train`'s order.
pub fn split_segments(
    train: &[usize],
    segment_len: usize,
    fraction: f64,
    seed: u64,
) -> (Vec<usize>, Vec<usize>) {
    let seg = |k: usize| k / segment_len.max(1);
    let mut segments: Vec<usize> = train.iter().map(|&k| seg(k)).collect();
    segments.sort_unstable();
    segments.dedup();
    segments.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
    let want = (train.len() as f64 * fraction).round() as usize;
    let mut held = std::collections::HashSet::new();
    let mut n_held = 0;
    for s in segments {
        if n_held >= want {
            break;
        }
        held.insert(s);
        n_held += train.iter().filter(|&&k| seg(k) == s).count();
    }
    train.iter().partition(|&&k| !held.contains(&seg(k)))
}

/// The randomized-PCA sketch of the feature basis.
pub fn basis_sketch(cfg: &Config) -> Randomized {
    Randomized {
        oversample: 20,
        power_iters: cfg.learn.basis_power_iters,
        seed: cfg.seeds.learn_basis,
    }
}

/// GP settings from `[learn]`.
pub fn gp_settings(cfg: &Config) -> GpSettings {
    let l = &cfg.learn;
    GpSettings {
        hyper: HyperSettings {
            kind: l.kernel,
            subset: l.hyper_subset,
            restarts: l.hyper_restarts,
            lbfgs: LbfgsSettings {
                max_iters: l.hyper_max_iters,
                ..Default::default()
            },
        },
        shared: l.shared_hyperparameters,
        variance_neighbors: l.variance_neighbors,
        seed: cfg.seeds.learn_gp,
    }
}

/// An unfitted method of `kind`: the shared GPLVM, or a reducer with the
/// configured dimension and neighbours followed by GP regression (a GPLVM
/// starts from the same kind of embedding of its own dimension).
pub fn stored_method(cfg: &Config, kind: ReducerKind) -> AnyMethod {
    let l = &cfg.learn;
    let base = |kind: ReducerKind, dims: usize| match kind {
        ReducerKind::Isomap => AnyReducer::Isomap(Isomap::new(dims, l.isomap_neighbors)),
        ReducerKind::Lle => AnyReducer::Lle(Lle::new(dims, l.lle_neighbors, l.lle_reg)),
        _ => AnyReducer::Pca(PcaReducer::new(dims)),
    };
    let gplvm = |init: ReducerKind| {
        AnyReducer::Gplvm(Box::new(Gplvm::new(
            l.gplvm,
            base(init, l.gplvm.dims),
            cfg.seeds.learn_gp,
        )))
    };
    let reducer = match kind {
        ReducerKind::Pca | ReducerKind::Isomap | ReducerKind::Lle => base(kind, l.dims),
        ReducerKind::GplvmPca => gplvm(ReducerKind::Pca),
        ReducerKind::GplvmLle => gplvm(ReducerKind::Lle),
        ReducerKind::GplvmIsomap => gplvm(ReducerKind::Isomap),
        ReducerKind::Sgplvm => {
            return AnyMethod::Shared(Sgplvm::new(l.sgplvm, cfg.seeds.learn_gp));
        }
    };
    AnyMethod::Pipeline(Pipeline::new(reducer, gp_settings(cfg)))
}

/// An unfitted method by name (one of [`METHODS`]).
pub fn method(cfg: &Config, name: &str) -> Result<Box<dyn Method>, LearnError> {
    if name == "knn" {
        return Ok(Box::new(Knn::new(cfg.learn.knn_neighbors)));
    }
    let kind = ReducerKind::value_variants()
        .iter()
        .find(|k| k.name() == name)
        .ok_or_else(|| {
            LearnError::Invalid(format!(
                "unknown method `{name}`: expected one of {}",
                METHODS.join(", ")
            ))
        })?;
    Ok(Box::new(stored_method(cfg, *kind)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_seeded_disjoint_and_sized() {
        let (a, b) = split(100, 84, 16, 5);
        assert_eq!((a.len(), b.len()), (84, 16));
        assert!(a.iter().all(|i| !b.contains(i)));
        assert_eq!(split(100, 84, 16, 5), (a.clone(), b));
        assert_ne!(split(100, 84, 16, 6).0, a);
        let cfg = Config::embedded().unwrap();
        assert_eq!(split_sizes(&cfg, 4320), (3645, 675));
        assert_eq!(split_sizes(&cfg, 100), (84, 16));
        assert!(method(&cfg, "nope").is_err());
    }

    #[test]
    fn segment_split_holds_out_whole_segments() {
        let (train, _) = split(320, 270, 50, 3);
        let (fit, val) = split_segments(&train, 32, 0.2, 9);
        assert_eq!(fit.len() + val.len(), train.len());
        assert!(fit.iter().chain(&val).all(|k| train.contains(k)));
        // About a fifth, rounded up to whole segments.
        assert!(val.len() >= 54 && val.len() < 54 + 32, "{}", val.len());
        assert!(fit.iter().all(|f| val.iter().all(|v| f / 32 != v / 32)));
        assert!(fit.windows(2).all(|w| w[0] < w[1]) && val.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(
            split_segments(&train, 32, 0.2, 9),
            (fit.clone(), val.clone())
        );
        // The same segments held out whatever the order of `train`.
        let mut shuffled = train.clone();
        shuffled.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(1));
        let (mut sf, mut sv) = split_segments(&shuffled, 32, 0.2, 9);
        sf.sort_unstable();
        sv.sort_unstable();
        assert_eq!((sf, sv), (fit, val.clone()));
        assert_ne!(split_segments(&train, 32, 0.2, 10).1, val);
    }
}
