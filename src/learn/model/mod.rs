//! The model file (`.vrm`): everything the online side needs, in one
//! versioned, checksummed binary file.
//!
//! ```text
//! offset 0   magic   b"VISROADM"
//!        8   version u32 LE (FORMAT_VERSION)
//!       12   flags   u32 LE (0)
//!       16   length  u64 LE: payload bytes
//!       24   payload: sections, each [tag: 4 ASCII bytes][length: u64 LE][bytes]
//!      end   CRC-32 (IEEE) of every byte before it, u32 LE
//! ```
//! Sections: `CONF` the configuration's TOML text (front-end parameters and
//! seeds included), `BKG0`/`BKG1` a background frame per camera (optional,
//! together), `BASE` the PCA basis, `METH` the method (a kind byte, 0
//! reducer + GP pipeline, 1 shared GPLVM started by PCA, or 2 shared GPLVM
//! followed by its start, then its parts), `NODE`
//! the training joint configurations (degrees), `SILH` their bit-packed
//! downscaled silhouettes, `HOOD` (version 3) the training inputs in the
//! method's input space and their median nearest-neighbour distance, which
//! the acceptance rule ([`crate::learn::gating`]) compares a goal's input
//! with, and `CALI` (optional) the σ calibration
//! ([`crate::learn::calibration`]; without it σ is the method's own).
//! Other tags (the roadmap's graph) are kept as raw [`Model::extra`]
//! sections for the stage that owns them. Loading checks
//! magic, version, length and checksum before decoding anything; files of
//! versions 1 and 2 lack `HOOD`, so the daemon could not tell an ambiguous
//! goal from a sure one with them, and they are refused.

mod codec;
mod parts;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use visroad_camera::Picture;

pub use codec::{ReadResult, Reader, Writer};

use super::basis::Basis;
use super::calibration::Calibration;
use super::error::LearnError;
use super::gating::{Judged, Neighbourhood, Rule};
use super::gp::Prediction;
use super::method::{AnyMethod, Method};
use super::points::Points;
use super::silhouette::Silhouettes;
use crate::kinematics::{ArmConfig, FILE_ANGLE_MARGIN_DEG};

pub const MAGIC: &[u8; 8] = b"VISROADM";
pub const FORMAT_VERSION: u32 = 3;
/// The oldest format version this build reads.
pub const MIN_FORMAT_VERSION: u32 = 3;
const HEADER: usize = 24;

/// A section tag.
pub type Tag = [u8; 4];

/// A model file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read model {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write model {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a visroad model file (expected magic \"VISROADM\" at its start)")]
    NotAModel { path: PathBuf },
    #[error(
        "{path} is a model of format version {found}; this visroad reads versions {min} to {supported} (version 3 added the training inputs that goal acceptance compares with): retrain it with `visroad train`",
        min = MIN_FORMAT_VERSION
    )]
    Version {
        path: PathBuf,
        found: u32,
        supported: u32,
    },
    #[error("{path} is truncated: the header announces {expected} bytes, the file has {actual}")]
    Truncated {
        path: PathBuf,
        expected: u64,
        actual: u64,
    },
    #[error("{path} is corrupt: checksum {stored:08x} stored, {computed:08x} computed")]
    Checksum {
        path: PathBuf,
        stored: u32,
        computed: u32,
    },
    #[error("{path} is corrupt: section {section}: {message}")]
    Section {
        path: PathBuf,
        section: String,
        message: String,
    },
    #[error("{path} has no {section} section")]
    Missing { path: PathBuf, section: String },
}

/// Everything a trained model holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The configuration it was trained with (TOML text, as loaded).
    pub config_toml: String,
    /// One arm-free frame per camera (gray or colour, as the dataset's),
    /// when the dataset had them.
    pub backgrounds: Option<[Picture; 2]>,
    pub basis: Basis,
    /// The method: a reducer + GP pipeline or the shared GPLVM.
    pub pipeline: AnyMethod,
    /// Training joint configurations (N × learned joints, degrees): the roadmap's nodes.
    pub nodes: Points,
    /// Downscaled silhouettes of the training pairs, in node order.
    pub silhouettes: Silhouettes,
    /// The training inputs and angles (the nodes) as the acceptance rule sees them.
    pub neighbourhood: Neighbourhood,
    /// The correction of the method's σ fitted on held-out pairs (the
    /// identity for a model trained without it).
    pub calibration: Calibration,
    /// Sections written by later stages, by tag.
    pub extra: BTreeMap<Tag, Vec<u8>>,
}

fn tag_name(t: &Tag) -> String {
    String::from_utf8_lossy(t).into_owned()
}

impl Model {
    /// Number of learned joints.
    pub fn n_joints(&self) -> usize {
        self.nodes.dim()
    }

    /// Angles ± σ from front-end features: the basis coordinates the method
    /// reads, then the method, then the σ calibration.
    pub fn predict(&self, y: &[f32]) -> Result<Prediction, LearnError> {
        let z = self.basis.project_first(y, self.pipeline.inputs_used())?;
        self.predict_input(&z)
    }

    /// Angles ± (calibrated) σ from the basis coordinates the method reads.
    pub fn predict_input(&self, z: &[f64]) -> Result<Prediction, LearnError> {
        let mut p = self.pipeline.predict(z)?;
        self.calibration.apply(&mut p.sigma);
        Ok(p)
    }

    /// Angles ± σ from front-end features and the acceptance rule's
    /// verdict on them, measured against the training inputs.
    pub fn judge(&self, y: &[f32], rule: &Rule) -> Result<Judged, LearnError> {
        let z = self.basis.project_first(y, self.pipeline.inputs_used())?;
        let prediction = self.predict_input(&z)?;
        let checks =
            self.neighbourhood
                .checks(rule.neighbours, &z, &prediction.mean, &prediction.sigma);
        Ok(Judged {
            refusal: rule.decide(&checks),
            prediction,
            checks,
        })
    }

    /// Checks the training configurations against the arm of the
    /// configuration stored with them: one angle per learned joint, each
    /// within [`ArmConfig::file_angle_bounds`]. The roadmap and k-means
    /// built from them assume no more.
    pub fn check_nodes(&self, arm: &ArmConfig, path: &Path) -> Result<(), ModelError> {
        let bounds = arm.file_angle_bounds();
        let bad = |message: String| ModelError::Section {
            path: path.to_path_buf(),
            section: "NODE".into(),
            message,
        };
        if self.nodes.dim() != bounds.len() {
            return Err(bad(format!(
                "configurations of {} joints, but its configuration learns {}",
                self.nodes.dim(),
                bounds.len()
            )));
        }
        for (i, q) in self.nodes.rows().enumerate() {
            for (k, (&a, &[lo, hi])) in q.iter().zip(&bounds).enumerate() {
                if !(lo..=hi).contains(&a) {
                    return Err(bad(format!(
                        "training configuration {i}: joint {k} = {a:?} deg lies outside [{lo}, {hi}] (its limits with a {FILE_ANGLE_MARGIN_DEG} degree margin)"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut sections: Vec<(Tag, Vec<u8>)> = Vec::new();
        let mut w = Writer::default();
        w.str(&self.config_toml);
        sections.push((*b"CONF", std::mem::take(&mut w.buf)));
        if let Some(bg) = &self.backgrounds {
            for (tag, img) in [(*b"BKG0", &bg[0]), (*b"BKG1", &bg[1])] {
                parts::put_image(&mut w, img);
                sections.push((tag, std::mem::take(&mut w.buf)));
            }
        }
        parts::put_basis(&mut w, &self.basis);
        sections.push((*b"BASE", std::mem::take(&mut w.buf)));
        parts::put_method(&mut w, &self.pipeline);
        sections.push((*b"METH", std::mem::take(&mut w.buf)));
        parts::put_points(&mut w, &self.nodes);
        sections.push((*b"NODE", std::mem::take(&mut w.buf)));
        parts::put_silhouettes(&mut w, &self.silhouettes);
        sections.push((*b"SILH", std::mem::take(&mut w.buf)));
        parts::put_neighbourhood(&mut w, &self.neighbourhood);
        sections.push((*b"HOOD", std::mem::take(&mut w.buf)));
        if !self.calibration.is_identity() {
            parts::put_calibration(&mut w, &self.calibration);
            sections.push((*b"CALI", std::mem::take(&mut w.buf)));
        }
        for (tag, bytes) in &self.extra {
            sections.push((*tag, bytes.clone()));
        }
        let payload_len: usize = sections.iter().map(|(_, b)| 12 + b.len()).sum();
        let mut out = Vec::with_capacity(HEADER + payload_len + 4);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&(payload_len as u64).to_le_bytes());
        for (tag, bytes) in &sections {
            out.extend_from_slice(tag);
            out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            out.extend_from_slice(bytes);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Writes the model to `path` (via a temporary file, so a crash never leaves half a model).
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let err = |source| ModelError::Write {
            path: path.to_path_buf(),
            source,
        };
        let tmp = path.with_extension("vrm.partial");
        let written =
            std::fs::write(&tmp, self.to_bytes()).and_then(|()| std::fs::rename(&tmp, path));
        if written.is_err() {
            // Whatever was written of it is of no use; a failure to remove it
            // (nothing was created) changes nothing.
            let _ = std::fs::remove_file(&tmp);
        }
        written.map_err(err)
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let bytes = crate::input_file::read(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Checks and decodes the bytes of a model file (`path` only names it in errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, ModelError> {
        let path_buf = || path.to_path_buf();
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(ModelError::NotAModel { path: path_buf() });
        }
        if bytes.len() < HEADER {
            return Err(ModelError::Truncated {
                path: path_buf(),
                expected: HEADER as u64 + 4,
                actual: bytes.len() as u64,
            });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if !(MIN_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(ModelError::Version {
                path: path_buf(),
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let payload_len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
        let expected = payload_len.saturating_add(HEADER as u64 + 4);
        if expected != bytes.len() as u64 {
            return Err(ModelError::Truncated {
                path: path_buf(),
                expected,
                actual: bytes.len() as u64,
            });
        }
        let body = bytes.len() - 4;
        let stored = u32::from_le_bytes(bytes[body..].try_into().expect("4 bytes"));
        let computed = crc32fast::hash(&bytes[..body]);
        if stored != computed {
            return Err(ModelError::Checksum {
                path: path_buf(),
                stored,
                computed,
            });
        }
        let mut sections: BTreeMap<Tag, &[u8]> = BTreeMap::new();
        let mut r = Reader::new(&bytes[HEADER..body]);
        let bad = |section: &str, message: String| ModelError::Section {
            path: path_buf(),
            section: section.into(),
            message,
        };
        while !r.is_done() {
            let t = r
                .u32("section tag")
                .map_err(|m| bad("table", m))?
                .to_le_bytes();
            let data = r.bytes("section").map_err(|m| bad(&tag_name(&t), m))?;
            if sections.insert(t, data).is_some() {
                return Err(bad(&tag_name(&t), "appears twice".into()));
            }
        }
        let mut take = |tag: &Tag| -> Result<&[u8], ModelError> {
            sections.remove(tag).ok_or_else(|| ModelError::Missing {
                path: path_buf(),
                section: tag_name(tag),
            })
        };
        fn decode<T>(
            tag: &Tag,
            data: &[u8],
            f: impl FnOnce(&mut Reader<'_>) -> ReadResult<T>,
            bad: &impl Fn(&str, String) -> ModelError,
        ) -> Result<T, ModelError> {
            let mut r = Reader::new(data);
            let v = f(&mut r).map_err(|m| bad(&tag_name(tag), m))?;
            if !r.is_done() {
                return Err(bad(&tag_name(tag), "unexpected bytes after its end".into()));
            }
            Ok(v)
        }
        let config_toml = decode(
            b"CONF",
            take(b"CONF")?,
            |r| r.str("configuration text"),
            &bad,
        )?;
        let basis = decode(b"BASE", take(b"BASE")?, parts::get_basis, &bad)?;
        let pipeline = decode(b"METH", take(b"METH")?, parts::get_method, &bad)?;
        let nodes = decode(
            b"NODE",
            take(b"NODE")?,
            |r| parts::get_points(r, "training configurations"),
            &bad,
        )?;
        let silhouettes = decode(b"SILH", take(b"SILH")?, parts::get_silhouettes, &bad)?;
        let neighbourhood = decode(
            b"HOOD",
            take(b"HOOD")?,
            |r| parts::get_neighbourhood(r, &nodes, basis.dim()),
            &bad,
        )?;
        let calibration = match take(b"CALI").ok() {
            Some(data) => decode(
                b"CALI",
                data,
                |r| parts::get_calibration(r, nodes.dim()),
                &bad,
            )?,
            None => Calibration::default(),
        };
        let backgrounds = match (take(b"BKG0").ok(), take(b"BKG1").ok()) {
            (Some(a), Some(b)) => Some([
                decode(b"BKG0", a, |r| parts::get_image(r, "background"), &bad)?,
                decode(b"BKG1", b, |r| parts::get_image(r, "background"), &bad)?,
            ]),
            (None, None) => None,
            _ => {
                return Err(bad(
                    "BKG0/BKG1",
                    "one camera's background without the other's".into(),
                ));
            }
        };
        if !silhouettes.is_empty() && silhouettes.len() != nodes.len() {
            return Err(bad(
                "SILH",
                format!(
                    "{} silhouette pairs for {} training configurations",
                    silhouettes.len(),
                    nodes.len()
                ),
            ));
        }
        let extra = sections.into_iter().map(|(t, b)| (t, b.to_vec())).collect();
        Ok(Self {
            config_toml,
            backgrounds,
            basis,
            pipeline,
            nodes,
            silhouettes,
            neighbourhood,
            calibration,
            extra,
        })
    }
}
