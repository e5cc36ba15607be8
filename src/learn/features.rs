//! Feature vectors of a whole dataset: the vision front end run over each
//! camera's frames in file order, as a video (or over the dataset's masks),
//! with the downscaled silhouettes kept bit-packed. The result is cached in
//! `DIR/.visroad-cache/` in a versioned, checksummed file whose name and
//! header carry a hash of everything the features depend on (front-end
//! configuration and seeds, camera sizes, the labels file, the source, and
//! the bytes of every frame, mask and background read), so a changed
//! configuration or dataset never reads stale features. Size and mtime
//! would not do: a re-render writes frames of the same size, and a copy
//! can keep the old mtime. Hashing is a plain read of each file, far less
//! than the PNG decoding and background subtraction it saves.

use std::path::{Path, PathBuf};

use super::model::{Reader, Writer};
use super::silhouette::Silhouettes;
use crate::config::Config;
use crate::dataset::{Dataset, DatasetError, JOINTS_CSV};
use crate::vision::{Frontend, VisionError};

const CACHE_MAGIC: &[u8; 8] = b"VRFEAT01";

/// Where the features come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Background subtraction over the frames (the online path).
    Frames,
    /// The dataset's ground-truth masks (`--masks`).
    Masks,
}

/// Features and silhouettes of every pair of a dataset, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSet {
    pub dim: usize,
    /// N × dim, row-major.
    pub features: Vec<f32>,
    pub silhouettes: Silhouettes,
}

impl FeatureSet {
    pub fn len(&self) -> usize {
        self.features.len() / self.dim.max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    pub fn row(&self, k: usize) -> &[f32] {
        &self.features[k * self.dim..(k + 1) * self.dim]
    }

    /// The rows `idx`, in that order.
    pub fn select_rows(&self, idx: &[usize]) -> Vec<f32> {
        idx.iter()
            .flat_map(|&k| self.row(k).iter().copied())
            .collect()
    }
}

/// Running the front end over a dataset failed.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    #[error("reading the dataset")]
    Dataset(#[from] DatasetError),
    #[error("vision front end")]
    Vision(#[from] VisionError),
    #[error("dataset {path} has no masks/ folder, which --masks needs")]
    NoMasks { path: PathBuf },
}

/// Runs the front end over every pair of `ds` (`progress(k)` after pair k).
pub fn compute(
    cfg: &Config,
    ds: &Dataset,
    source: Source,
    progress: &dyn Fn(usize),
) -> Result<FeatureSet, FeatureError> {
    if source == Source::Masks && !ds.has_masks() {
        return Err(FeatureError::NoMasks {
            path: ds.root().to_path_buf(),
        });
    }
    let backgrounds = ds.background_pair()?;
    let mut fe = Frontend::new(cfg, backgrounds.as_ref().map(|b| [&b[0], &b[1]]))?;
    let dim = fe.dim();
    let [w, h] = cfg.vision.downscale;
    let mut out = FeatureSet {
        dim,
        features: Vec::with_capacity(ds.len() * dim),
        silhouettes: Silhouettes::new(w, h),
    };
    for k in 0..ds.len() {
        let y = match source {
            Source::Frames => {
                let pair = [ds.picture(0, k)?, ds.picture(1, k)?];
                fe.features([&pair[0], &pair[1]])?
            }
            Source::Masks => {
                let m0 = ds.mask(0, k)?.expect("has_masks checked");
                let m1 = ds.mask(1, k)?.expect("has_masks checked");
                fe.features_from_masks([&m0, &m1])?
            }
        };
        out.features.extend_from_slice(&y);
        out.silhouettes
            .push(fe.last_downscaled(), cfg.learn.silhouette_min_fill);
        progress(k + 1);
    }
    Ok(out)
}

/// FNV-1a, 64 bit: a stable hash for cache keys (std's hasher is not stable across releases).
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// Hash of everything the features of `ds` depend on, the content of
/// every input file included.
pub fn cache_key(cfg: &Config, ds: &Dataset, source: Source) -> Result<u64, FeatureError> {
    let csv = ds.root().join(JOINTS_CSV);
    let labels =
        crate::input_file::read(&csv).map_err(|source| DatasetError::Io { path: csv, source })?;
    let text = format!(
        "{CACHE_MAGIC:?}|{source:?}|{:?}|{:?}|{}|{}|{}|{}|{}",
        cfg.vision,
        cfg.cameras,
        cfg.seeds.vibe,
        cfg.seeds.projection,
        cfg.learn.silhouette_min_fill,
        ds.has_background(),
        ds.len()
    );
    let mut h = fnv1a(&labels, fnv1a(text.as_bytes(), 0xcbf2_9ce4_8422_2325));
    for path in ds.feature_inputs(source == Source::Masks) {
        let bytes =
            crate::input_file::read(&path).map_err(|source| DatasetError::Io { path, source })?;
        // The length first, so moving bytes from one file to the next changes the key.
        h = fnv1a(&(bytes.len() as u64).to_le_bytes(), h);
        h = fnv1a(&bytes, h);
    }
    Ok(h)
}

fn cache_path(ds: &Dataset, key: u64) -> PathBuf {
    ds.root()
        .join(".visroad-cache")
        .join(format!("features-{key:016x}.bin"))
}

fn encode(set: &FeatureSet, key: u64) -> Vec<u8> {
    let mut w = Writer::default();
    w.buf.extend_from_slice(CACHE_MAGIC);
    w.u64(key);
    w.usize(set.dim);
    w.f32s(&set.features);
    w.u32(set.silhouettes.width);
    w.u32(set.silhouettes.height);
    w.u64s(&set.silhouettes.words);
    let crc = crc32fast::hash(&w.buf);
    w.u32(crc);
    w.buf
}

fn decode(bytes: &[u8], key: u64) -> Result<FeatureSet, String> {
    if bytes.len() < 12 || &bytes[..8] != CACHE_MAGIC {
        return Err("not a feature cache of this version".into());
    }
    let body = bytes.len() - 4;
    let stored = u32::from_le_bytes(bytes[body..].try_into().expect("4 bytes"));
    if crc32fast::hash(&bytes[..body]) != stored {
        return Err("checksum mismatch".into());
    }
    let mut r = Reader::new(&bytes[8..body]);
    if r.u64("key")? != key {
        return Err("made for another configuration or dataset".into());
    }
    let dim = r.usize("dim")?;
    let features = r.f32s("features")?;
    let silhouettes = Silhouettes {
        width: r.u32("silhouettes")?,
        height: r.u32("silhouettes")?,
        words: r.u64s("silhouettes")?,
    };
    let set = FeatureSet {
        dim,
        features,
        silhouettes,
    };
    if dim == 0
        || !set.features.len().is_multiple_of(dim)
        || set.silhouettes.len() != set.len()
        || !r.is_done()
    {
        return Err("inconsistent sizes".into());
    }
    Ok(set)
}

/// [`compute`], reading and writing the dataset's feature cache. Returns the
/// features and whether they came from the cache.
pub fn cached(
    cfg: &Config,
    ds: &Dataset,
    source: Source,
    progress: &dyn Fn(usize),
) -> Result<(FeatureSet, bool), FeatureError> {
    let key = cache_key(cfg, ds, source)?;
    let path = cache_path(ds, key);
    if let Ok(bytes) = std::fs::read(&path) {
        match decode(&bytes, key) {
            Ok(set) if set.len() == ds.len() => return Ok((set, true)),
            Ok(_) => {
                tracing::warn!(path = %path.display(), "feature cache has the wrong number of pairs; recomputing")
            }
            Err(e) => {
                tracing::warn!(path = %path.display(), error = %e, "feature cache unusable; recomputing")
            }
        }
    }
    let set = compute(cfg, ds, source, progress)?;
    if let Err(e) = write_atomic(&path, &encode(&set, key)) {
        tracing::warn!(path = %path.display(), error = %e, "could not write the feature cache");
    }
    Ok((set, false))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_bytes_round_trip_and_refuse_another_key_or_damage() {
        let mut silhouettes = Silhouettes::new(3, 2);
        silhouettes.push([&[1.0; 6], &[0.0; 6]], 0.5);
        silhouettes.push([&[0.0; 6], &[1.0; 6]], 0.5);
        let set = FeatureSet {
            dim: 3,
            features: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            silhouettes,
        };
        let bytes = encode(&set, 42);
        assert_eq!(decode(&bytes, 42).unwrap(), set);
        assert!(
            decode(&bytes, 43)
                .unwrap_err()
                .contains("another configuration")
        );
        let mut bad = bytes.clone();
        bad[20] ^= 1;
        assert!(decode(&bad, 42).unwrap_err().contains("checksum"));
    }

    /// A dataset of 3 small gray pairs with backgrounds and masks, and a
    /// configuration of its size.
    fn small_dataset(root: &Path) -> Config {
        use crate::dataset::DatasetWriter;
        use visroad_camera::GrayImage;
        let text = crate::config::DEFAULT_TOML
            .replace("width = 640", "width = 220")
            .replace("height = 480", "height = 165");
        let cfg = Config::from_toml(&text, crate::config::ConfigSource::Embedded).unwrap();
        let img = |v: u8| GrayImage::from_vec(220, 165, vec![v; 220 * 165]).unwrap();
        let w = DatasetWriter::create(root, false, true).unwrap();
        for i in 0..3 {
            w.write_pair(i, &[img(1), img(2)], Some(&[img(0), img(255)]))
                .unwrap();
        }
        w.write_background(0, &img(3)).unwrap();
        w.write_background(1, &img(3)).unwrap();
        w.finish((0..3).collect(), vec![vec![0.0, 0.5, -1.0]; 3])
            .unwrap();
        cfg
    }

    #[test]
    fn a_frame_re_rendered_or_corrupted_in_place_changes_the_cache_key() {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = small_dataset(tmp.path());
        let key = || {
            let ds = Dataset::open(tmp.path(), &cfg).unwrap();
            cache_key(&cfg, &ds, Source::Frames).unwrap()
        };
        let first = key();
        assert_eq!(key(), first, "the same bytes give the same key");
        // Re-rendered: same size, same labels, other pixels.
        let frame = crate::dataset::frame_path(tmp.path(), 0, 1);
        let other = visroad_camera::GrayImage::from_vec(220, 165, vec![9; 220 * 165]).unwrap();
        crate::imageio::write_gray(&frame, &other).unwrap();
        let rerendered = key();
        assert_ne!(rerendered, first);
        // Corrupted: one byte flipped, the length kept.
        let mut bytes = std::fs::read(&frame).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x40;
        std::fs::write(&frame, &bytes).unwrap();
        assert_ne!(key(), rerendered);
        // A mask changes the key of the masks source, not of the frames.
        let ds = Dataset::open(tmp.path(), &cfg).unwrap();
        let (frames, masks) = (
            cache_key(&cfg, &ds, Source::Frames).unwrap(),
            cache_key(&cfg, &ds, Source::Masks).unwrap(),
        );
        let mask = crate::dataset::mask_path(tmp.path(), 1, 2);
        crate::imageio::write_gray(&mask, &other).unwrap();
        assert_eq!(cache_key(&cfg, &ds, Source::Frames).unwrap(), frames);
        assert_ne!(cache_key(&cfg, &ds, Source::Masks).unwrap(), masks);
    }
}
