//! `[ros2]`: the daemon's ROS 2 bridge (DDS, no ROS installation needed).

use serde::Deserialize;

use super::seconds;
use super::validate::{Violation, count_within, fail, rate_within};

/// `[ros2]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ros2Config {
    /// Whether the daemon joins the DDS domain. Anyone on the network who
    /// can reach the domain can publish goals, so it is off by default.
    pub enabled: bool,
    /// The DDS domain, as `ROS_DOMAIN_ID`.
    pub domain_id: u16,
    /// The namespace of the node and its topics.
    pub namespace: String,
    /// How often `joint_states` carries the controller's latest reading.
    pub joint_states_hz: f64,
}

impl Ros2Config {
    pub(super) fn validate(&self) -> Result<(), Violation> {
        // 232 is the largest domain whose ports fit the RTPS port mapping.
        count_within("ros2.domain_id", self.domain_id as usize, 0..=232)?;
        rate_within(
            "ros2.joint_states_hz",
            self.joint_states_hz,
            seconds::POLL_RATE,
        )?;
        let ns = &self.namespace;
        let tokens_ok = ns.split('/').skip(1).all(|t| {
            !t.is_empty()
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
        if !ns.starts_with('/') || !tokens_ok {
            return fail(
                "ros2.namespace",
                format!(
                    "must be an absolute ROS 2 name of letters, digits and `_` such as \
                     /visroad, got `{ns}`"
                ),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(ns: &str, domain_id: u16) -> Result<(), Violation> {
        Ros2Config {
            enabled: true,
            domain_id,
            namespace: ns.into(),
            joint_states_hz: 30.0,
        }
        .validate()
    }

    #[test]
    fn namespaces_and_domains_are_checked() {
        with("/visroad", 0).unwrap();
        with("/lab/arm_1", 232).unwrap();
        for bad in ["visroad", "/", "/visroad/", "/a b", "/1arm", "//x"] {
            let e = with(bad, 0).unwrap_err();
            assert!(format!("{e:?}").contains("ros2.namespace"), "{bad}: {e:?}");
        }
        assert!(format!("{:?}", with("/v", 233).unwrap_err()).contains("ros2.domain_id"));
    }
}
