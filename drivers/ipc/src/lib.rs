//! The client-facing contract of the visroad daemon over iceoryx2: versioned
//! service names, the `#[repr(C)]` message types, the validation every goal
//! passes before use, and helpers that open each service with the one set
//! of quality-of-service settings daemon and clients must agree on.
//!
//! This is the only crate a client program needs. Everything is versioned:
//! a change of layout is a new `v` in the names and the type names.

mod codes;
mod goal;
mod messages;
mod private;
mod services;

pub use codes::{
    AbortReason, ArmState, CameraState, GoalEvent, GoalKind, Mode, PixelCode, RejectReason,
    WireCode,
};
pub use goal::{GoalLimits, ValidGoal, validate_goal};
pub use messages::{
    EstimateMsg, GoalRequestHeader, GoalResponse, HaltRequest, HaltResponse, ImageDesc,
    REASON_TEXT_BYTES, ReasonText, StatusMsg,
};
pub use private::keep_registry_private;
pub use services::{IpcError, Services, node_config};

/// Protocol version carried in every request header.
pub const PROTOCOL_VERSION: u32 = 1;

/// Joint slots in every fixed-layout message. A CRS A465 has six axes; a
/// configuration with more joints cannot be carried and is refused at load.
pub const MAX_JOINTS: usize = 6;

/// Versioned service names (under the iceoryx2 prefix of the deployment).
pub mod service {
    /// Joint-angle estimates (publish-subscribe).
    pub const ESTIMATE: &str = "visroad/v1/estimate";
    /// Goals (request-response, streamed responses).
    pub const GOAL: &str = "visroad/v1/goal";
    /// Stop now (request-response).
    pub const HALT: &str = "visroad/v1/halt";
    /// Daemon status (publish-subscribe, history 1).
    pub const STATUS: &str = "visroad/v1/status";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_carry_the_protocol_version() {
        let v = format!("/v{PROTOCOL_VERSION}/");
        for name in [
            service::ESTIMATE,
            service::GOAL,
            service::HALT,
            service::STATUS,
        ] {
            assert!(name.starts_with("visroad") && name.contains(&v), "{name}");
        }
    }
}
