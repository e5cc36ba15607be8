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

/// An iceoryx2 operation that failed, with what was being done.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {context}: {message}")]
pub struct IpcError {
    pub context: String,
    pub message: String,
}

impl IpcError {
    pub fn new(context: impl Into<String>, err: impl std::fmt::Debug) -> Self {
        Self {
            context: context.into(),
            message: format!("{err:?}"),
        }
    }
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
