//! The program's configuration: one TOML file, read with unknown keys
//! refused, then validated as a whole. The embedded default describes the
//! simulated CRS A465 (`calibration/sim-a465.toml`), so every command works
//! without a file; `--config FILE` replaces it entirely.

mod camera;
mod capture;
mod crs;
mod daemon;
mod dataset;
mod learn;
mod locate;
mod methods;
mod plan;
mod record;
pub mod seconds;
mod seeds;
mod serial;
mod sim;
mod validate;
mod vision;

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use crate::kinematics::{ArmConfig, JointConfig, LinkLengths};
pub use camera::CameraConfig;
pub use capture::{CaptureConfig, CaptureFormat};
pub use crs::{
    AciConfig, AciReplyConfig, CompletionConfig, CouplingConfig, CrsConfig, CrsSimConfig,
    EstopOutputConfig, PromptConfig,
};
pub use daemon::DaemonConfig;
pub use dataset::{DatasetConfig, Tour};
pub use learn::LearnConfig;
pub use methods::{GplvmSettings, LengthScales, Optimizer, ReducerKind, SgplvmSettings};
pub use plan::{GraphKind, KeepOutBox, PlanConfig};
/// The limits of `[plan]`'s quantities, also applied to a stored roadmap.
pub mod plan_limits {
    pub use super::plan::{
        CHECK_STEP_DEG, JOINT_WEIGHT, MAX_CLUSTERS, MAX_NEIGHBOURS, MAX_STEP_DEG,
    };
}
pub use record::{RecordCompression, RecordConfig};
pub use seeds::Seeds;
pub use serial::{FlowControlConfig, ParityConfig, SerialConfig};
pub use sim::{BoxObstacle, Disturbance, DisturbanceKind, MAX_SHIFT_PX, ScenePreset, SimConfig};
pub use vision::{
    ColorSpace, GainConfig, GaussianConfig, HealthConfig, PostFilterStep, ShadowConfig,
    SubtractorKind, VibeConfig, VibeInit, VisionConfig,
};

/// The embedded default configuration's text.
pub const DEFAULT_TOML: &str = include_str!("../../calibration/sim-a465.toml");
/// The name the embedded default is reported under in messages.
pub const DEFAULT_NAME: &str = "<embedded calibration/sim-a465.toml>";

/// The whole configuration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub arm: ArmConfig,
    pub cameras: Vec<CameraConfig>,
    pub serial: SerialConfig,
    pub crs: CrsConfig,
    pub sim: SimConfig,
    pub dataset: DatasetConfig,
    pub vision: VisionConfig,
    pub learn: LearnConfig,
    pub plan: PlanConfig,
    pub seeds: Seeds,
    pub daemon: DaemonConfig,
    pub capture: CaptureConfig,
    pub record: RecordConfig,
}

/// Where a configuration came from, for messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigSource {
    Embedded,
    File(PathBuf),
}

impl std::fmt::Display for ConfigSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Embedded => f.write_str(DEFAULT_NAME),
            Self::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// A configuration that could not be read or is not valid.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{source_name}: {message}")]
    Parse {
        source_name: ConfigSource,
        message: String,
    },
    #[error("{source_name}{}: key `{key}`: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        source_name: ConfigSource,
        key: String,
        line: Option<usize>,
        message: String,
    },
}

impl Config {
    /// The embedded default.
    pub fn embedded() -> Result<Self, ConfigError> {
        Self::from_toml(DEFAULT_TOML, ConfigSource::Embedded)
    }

    /// Reads `path`, or the embedded default when `None`.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigError> {
        match path {
            None => Self::embedded(),
            Some(p) => {
                let text =
                    crate::input_file::read_to_string(p).map_err(|source| ConfigError::Read {
                        path: p.to_path_buf(),
                        source,
                    })?;
                Self::from_toml(&text, ConfigSource::File(p.to_path_buf()))
            }
        }
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str, source_name: ConfigSource) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            source_name: source_name.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        if let Err(v) = cfg.validate() {
            return Err(ConfigError::Invalid {
                line: locate::line_of(text, &v.key),
                key: v.key,
                message: v.message,
                source_name,
            });
        }
        Ok(cfg)
    }

    /// A configuration stored by an earlier run (in a model file): keys
    /// added to the program since then are taken from the embedded
    /// configuration, so older models still load; everything the stored
    /// text gives is kept and checked as usual.
    pub fn from_stored_toml(text: &str, source_name: ConfigSource) -> Result<Self, ConfigError> {
        let parse = |t: &str, source_name: &ConfigSource| {
            t.parse::<toml::Table>().map_err(|e| ConfigError::Parse {
                source_name: source_name.clone(),
                message: e.to_string().trim_end().to_string(),
            })
        };
        let mut stored = parse(text, &source_name)?;
        fill_missing(&mut stored, &parse(DEFAULT_TOML, &ConfigSource::Embedded)?);
        let merged = toml::to_string(&stored).map_err(|e| ConfigError::Parse {
            source_name: source_name.clone(),
            message: e.to_string(),
        })?;
        Self::from_toml(&merged, source_name)
    }

    /// Number of learned joints (the length of every angle vector).
    pub fn n_learned(&self) -> usize {
        self.arm.learned.len()
    }
}

/// Copies into `into` every key of `from` it lacks, table by table.
fn fill_missing(into: &mut toml::Table, from: &toml::Table) {
    for (k, v) in from {
        match (into.get_mut(k), v) {
            (None, _) => {
                into.insert(k.clone(), v.clone());
            }
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => fill_missing(a, b),
            _ => {}
        }
    }
}

#[cfg(test)]
mod bounds_tests;
#[cfg(test)]
mod tests;
