//! The program's configuration: TOML, read with unknown keys refused, then
//! validated as a whole. The embedded default describes the simulated CRS
//! A465 (`calibration/sim-a465.toml`), so every command works without a
//! file; a file sets any subset of keys over it ([`layers`]).

mod camera;
mod capture;
mod crs;
mod daemon;
mod dataset;
pub mod layers;
mod learn;
mod live;
mod locate;
mod methods;
mod plan;
mod record;
mod ros2;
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
pub use layers::{Layer, Layered, load_files, search_path};
pub use learn::{LearnConfig, SigmaCalibration};
pub use live::LiveConfig;
pub use methods::{GplvmSettings, LengthScales, Optimizer, ReducerKind, SgplvmSettings};
pub use plan::{GraphKind, KeepOutBox, PlanConfig, ReportSpace};
/// The limits of `[plan]`'s quantities, also applied to a stored roadmap.
pub mod plan_limits {
    pub use super::plan::{
        CHECK_STEP_DEG, JOINT_WEIGHT, MAX_CLUSTERS, MAX_NEIGHBOURS, MAX_STEP_DEG,
    };
}
pub use record::{RecordCompression, RecordConfig, RecordImages};
pub use ros2::Ros2Config;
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
    pub live: LiveConfig,
    pub ros2: Ros2Config,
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

    /// `path` over the embedded default, or the embedded default alone
    /// when `None`.
    pub fn load(path: Option<&Path>) -> Result<Self, ConfigError> {
        let files: Vec<PathBuf> = path.map(Path::to_path_buf).into_iter().collect();
        Ok(load_files(&files)?.config)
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
        let stored = Layer {
            source: source_name,
            text: text.to_string(),
        };
        Ok(layers::merge(&[stored])?.config)
    }

    /// Number of learned joints (the length of every angle vector).
    pub fn n_learned(&self) -> usize {
        self.arm.learned.len()
    }
}

#[cfg(test)]
mod bounds_tests;
#[cfg(test)]
mod tests;
