//! Opening the daemon's services with one canonical set of quality-of-
//! service settings. iceoryx2 refuses to open a service whose settings
//! differ from the creator's, so daemon and clients both open through here.

use iceoryx2::config::Config;
use iceoryx2::node::Node;
use iceoryx2::prelude::{FileName, SemanticString, ServiceName};
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::{publish_subscribe, request_response};

use crate::messages::{
    EstimateMsg, GoalRequestHeader, GoalResponse, HaltRequest, HaltResponse, StatusMsg,
};
use crate::service;

/// Clients that may have goals in flight at once.
pub const MAX_CLIENTS: usize = 8;
/// Responses a goal may have queued for a slow client (Accepted, Progress…, Done).
pub const RESPONSE_BUFFER: usize = 64;

/// An iceoryx2 operation that failed, with what was being done and, for
/// the failures a user can meet, what to do about it.
#[derive(Debug, thiserror::Error)]
#[error("{context}: {}(iceoryx2: {message})", advice.map_or(String::new(), |a| format!("{a} ")))]
pub struct IpcError {
    pub context: String,
    /// iceoryx2's own name for the failure (its `Debug` text).
    pub message: String,
    /// What the failure means for a visroad user and what to do.
    pub advice: Option<&'static str>,
}

impl IpcError {
    pub fn new(context: impl Into<String>, err: impl std::fmt::Debug) -> Self {
        let message = format!("{err:?}");
        Self {
            context: context.into(),
            advice: advice(&message),
            message,
        }
    }
}

/// iceoryx2 names its failures after its own internals
/// (`ExceedsMaxSupportedClients`, `InternalError`); a user needs the cause
/// in this deployment's terms. Matched on the variant's name, since the
/// error types differ per call.
fn advice(message: &str) -> Option<&'static str> {
    const ADVICE: &[(&str, &str)] = &[
        (
            "ExceedsMaxSupportedClients",
            "every client slot of the daemon is taken (at most 8 `visroad goal`, `halt` and `watch` at once): let one finish and try again",
        ),
        (
            "ExceedsMaxSupportedServers",
            "another visroad daemon already serves this IPC domain: stop it, or give this one another daemon.ipc_prefix",
        ),
        (
            "ExceedsMaxNumberOfNodes",
            "too many visroad processes are attached to this IPC domain: end an idle `visroad watch` or `goal` and try again",
        ),
        (
            "InsufficientPermissions",
            "this user may not open the daemon's IPC files: run as the daemon's user (or a member of its group)",
        ),
        (
            "InternalError",
            "iceoryx2 could not open its files for this IPC domain, typically because another user created them: run as the daemon's user, or set another daemon.ipc_prefix",
        ),
        (
            "InternalFailure",
            "iceoryx2 could not open its files for this IPC domain, typically because another user created them: run as the daemon's user, or set another daemon.ipc_prefix",
        ),
        (
            "UnableToGenerateUniqueNodeId",
            "iceoryx2's node registry for this IPC domain is unusable (damaged or owned by another user): stop the daemon, remove the domain's files in /dev/shm and start it again",
        ),
        (
            "ServiceInCorruptedState",
            "the daemon's IPC service is damaged (a process died while creating it): stop the daemon, remove the domain's files in /dev/shm and start it again",
        ),
        (
            "HangsInCreation",
            "the daemon's IPC service never finished being created (a process died while creating it): stop the daemon, remove the domain's files in /dev/shm and start it again",
        ),
        (
            "IncompatibleRequestOrResponseType",
            "the daemon speaks another version of the visroad protocol: use the visroad binary the daemon runs",
        ),
        (
            "IncompatibleTypes",
            "the daemon speaks another version of the visroad protocol: use the visroad binary the daemon runs",
        ),
        (
            "VersionMismatch",
            "the daemon was built with another iceoryx2 version: use the visroad binary the daemon runs",
        ),
        (
            "IsMarkedForDestruction",
            "the daemon is shutting down: wait for it to exit and start it again",
        ),
    ];
    // A whole word of the Debug text (`ClientCreateError(ExceedsMaxSupportedClients)`).
    ADVICE
        .iter()
        .find(|(name, _)| {
            message
                .split(|c: char| !c.is_alphanumeric())
                .any(|w| w == *name)
        })
        .map(|(_, a)| *a)
}

/// The iceoryx2 configuration of a deployment: only nodes with the same
/// `prefix` see each other, which isolates dry runs and tests.
pub fn node_config(prefix: &str) -> Result<Config, IpcError> {
    let mut cfg = Config::global_config().clone();
    cfg.global.prefix = FileName::new(prefix.as_bytes())
        .map_err(|e| IpcError::new(format!("prefix `{prefix}` is not a valid file name"), e))?;
    Ok(cfg)
}

fn name(s: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(s).map_err(|e| IpcError::new(format!("service name {s}"), e))
}

/// The four services of the daemon, opened (or created) on one node.
pub struct Services<S: Service> {
    pub estimate: publish_subscribe::PortFactory<S, EstimateMsg, ()>,
    pub status: publish_subscribe::PortFactory<S, StatusMsg, ()>,
    pub goal: request_response::PortFactory<S, [u8], GoalRequestHeader, GoalResponse, ()>,
    pub halt: request_response::PortFactory<S, HaltRequest, (), HaltResponse, ()>,
}

impl<S: Service> Services<S> {
    pub fn open(node: &Node<S>) -> Result<Self, IpcError> {
        let estimate = node
            .service_builder(&name(service::ESTIMATE)?)
            .publish_subscribe::<EstimateMsg>()
            .enable_safe_overflow(true)
            .history_size(1)
            .subscriber_max_buffer_size(4)
            .max_subscribers(8)
            .open_or_create()
            .map_err(|e| IpcError::new(service::ESTIMATE, e))?;
        let status = node
            .service_builder(&name(service::STATUS)?)
            .publish_subscribe::<StatusMsg>()
            .enable_safe_overflow(true)
            .history_size(1)
            .subscriber_max_buffer_size(2)
            .max_subscribers(8)
            .open_or_create()
            .map_err(|e| IpcError::new(service::STATUS, e))?;
        let goal = node
            .service_builder(&name(service::GOAL)?)
            .request_response::<[u8], GoalResponse>()
            .request_user_header::<GoalRequestHeader>()
            .enable_fire_and_forget_requests(false)
            .max_clients(MAX_CLIENTS)
            .max_servers(1)
            .max_active_requests_per_client(2)
            .max_response_buffer_size(RESPONSE_BUFFER)
            .open_or_create()
            .map_err(|e| IpcError::new(service::GOAL, e))?;
        let halt = node
            .service_builder(&name(service::HALT)?)
            .request_response::<HaltRequest, HaltResponse>()
            .enable_fire_and_forget_requests(false)
            .max_clients(MAX_CLIENTS)
            .max_servers(1)
            .open_or_create()
            .map_err(|e| IpcError::new(service::HALT, e))?;
        Ok(Self {
            estimate,
            status,
            goal,
            halt,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    enum ClientCreateError {
        ExceedsMaxSupportedClients,
    }

    #[test]
    fn a_full_client_table_says_to_let_another_client_finish() {
        let e = IpcError::new(
            "creating a goal client",
            ClientCreateError::ExceedsMaxSupportedClients,
        );
        let text = e.to_string();
        assert!(
            text.starts_with("creating a goal client: every client slot"),
            "{text}"
        );
        assert!(
            text.ends_with("(iceoryx2: ExceedsMaxSupportedClients)"),
            "{text}"
        );
    }

    #[test]
    fn a_wrong_users_internal_error_says_whose_files_they_are() {
        let text = IpcError::new("creating a client node", "InternalError").to_string();
        assert!(text.contains("run as the daemon's user"), "{text}");
    }

    #[test]
    fn a_failure_without_advice_keeps_iceoryx2s_name() {
        let text = IpcError::new("sending the goal", "ConnectionBroken").to_string();
        assert_eq!(text, "sending the goal: (iceoryx2: \"ConnectionBroken\")");
    }
}
