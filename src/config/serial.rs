//! The serial line to the CRS controller. Profile N uses 8 data bits; the
//! rest is configurable (docs/crs-protocol.md §2 lists what real setups used).

use serde::Deserialize;

/// `[serial]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerialConfig {
    /// Device path; prefer a stable `/dev/serial/by-id/...` name.
    pub port: String,
    pub baud: u32,
    pub parity: ParityConfig,
    /// 1 or 2.
    pub stop_bits: u8,
    pub flow_control: FlowControlConfig,
    /// Longest single write, in milliseconds.
    pub write_timeout_ms: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParityConfig {
    None,
    Odd,
    Even,
}

/// `software` is XON/XOFF, `hardware` RTS/CTS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlowControlConfig {
    None,
    Software,
    Hardware,
}
