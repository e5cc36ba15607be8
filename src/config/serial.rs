//! The serial line to the CRS controller.

use serde::Deserialize;

/// `[serial]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerialConfig {
    /// Device path; prefer a stable `/dev/serial/by-id/...` name.
    pub port: String,
    pub baud: u32,
}
