//! The client-facing contract of the visroad daemon: service names and the
//! fixed-layout message types exchanged over iceoryx2.
//!
//! This is the only crate a client program needs. Everything here is
//! versioned: a change of layout is a new `v` in the names.

/// Protocol version carried in every request header.
pub const PROTOCOL_VERSION: u32 = 1;

/// Joint slots in every fixed-layout message. A CRS A465 has six axes; a
/// configuration with more joints cannot be carried and is refused at load.
pub const MAX_JOINTS: usize = 6;

/// Versioned service names, under the daemon's prefix.
pub mod service {
    /// Joint-angle estimates (publish-subscribe).
    pub const ESTIMATE: &str = "visroad/v1/estimate";
    /// Goals (request-response).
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
