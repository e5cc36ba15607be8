//! The IPC thread: the one owner of the daemon's iceoryx2 node and ports
//! (they are not `Send`). It takes goal and halt requests, validates every
//! field before anything else sees them, answers malformed ones itself, and
//! hands the rest to the control plane over bounded channels; responses,
//! estimates and status come back the same way and are sent from here.
//!
//! A client that vanishes (even by SIGKILL) only costs its pending
//! responses: sends to it fail or find it disconnected, and its request is
//! dropped without blocking anything.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::time::Duration;

use iceoryx2::active_request::ActiveRequest;
use iceoryx2::prelude::*;
use visroad_ipc::{
    EstimateMsg, GoalEvent, GoalLimits, GoalRequestHeader, GoalResponse, HaltRequest, HaltResponse,
    IpcError, PROTOCOL_VERSION, ReasonText, RejectReason, Services, StatusMsg, node_config,
    validate_goal,
};

use super::health::Heartbeat;

/// How often the thread polls its ports and channels.
const TICK: Duration = Duration::from_millis(1);

/// Identifies one request inside the daemon (client ids may collide).
pub type Ticket = u64;

/// A goal whose header and payload passed validation.
#[derive(Debug, Clone)]
pub struct IncomingGoal {
    pub ticket: Ticket,
    pub header: GoalRequestHeader,
    /// cam0's bytes followed by cam1's (empty for a joint goal).
    pub payload: Vec<u8>,
}

/// What the IPC thread hands to the control plane.
#[derive(Debug)]
pub enum FromIpc {
    Goal(IncomingGoal),
    Halt {
        ticket: Ticket,
        request_id: u64,
    },
    /// A goal's client went away; its goal continues or is preempted as usual.
    ClientGone(Ticket),
}

/// What the control plane sends out through the IPC thread.
#[derive(Debug)]
pub enum ToIpc {
    /// One response of a goal's stream; `last` ends the request (boxed:
    /// with its reason text it outweighs the other variants).
    Goal {
        ticket: Ticket,
        response: Box<GoalResponse>,
        last: bool,
    },
    Halt {
        ticket: Ticket,
        response: HaltResponse,
    },
    Estimate(EstimateMsg),
    /// Boxed: with the views' reasons it outweighs the other variants.
    Status(Box<StatusMsg>),
}

/// Settings of the IPC thread.
#[derive(Debug, Clone)]
pub struct IpcSettings {
    pub prefix: String,
    pub limits: GoalLimits,
}

type GoalRequest = ActiveRequest<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>;
type HaltActive = ActiveRequest<ipc::Service, HaltRequest, (), HaltResponse, ()>;

/// Runs the IPC loop until `stop` is set. Opening the services and
/// creating the ports happen before `ready` is sent, so the caller knows
/// clients can connect, or why they cannot (another daemon's ports).
pub fn run(
    settings: IpcSettings,
    to_control: SyncSender<FromIpc>,
    from_control: Receiver<ToIpc>,
    stop: Arc<AtomicBool>,
    heartbeat: Heartbeat,
    ready: SyncSender<Result<(), IpcError>>,
) {
    // The services are kept for as long as their ports run.
    let opened = open(&settings)
        .and_then(|(node, services)| Ok((Ports::create(&services)?, node, services)));
    let (ports, node, _services) = match opened {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let mut goals: HashMap<Ticket, GoalRequest> = HashMap::new();
    let mut halts: HashMap<Ticket, HaltActive> = HashMap::new();
    let mut next_ticket: Ticket = 1;
    while !stop.load(Ordering::Relaxed) {
        heartbeat.beat();
        ports.receive_goals(&settings, &to_control, &mut goals, &mut next_ticket);
        ports.receive_halts(&to_control, &mut halts, &mut next_ticket);
        while let Ok(msg) = from_control.try_recv() {
            ports.send(msg, &mut goals, &mut halts);
        }
        // Forget requests whose clients are gone, so nothing waits on them.
        goals.retain(|&ticket, req| {
            let alive = req.is_connected();
            if !alive {
                let _ = to_control.try_send(FromIpc::ClientGone(ticket));
            }
            alive
        });
        if node.wait(TICK).is_err() {
            break;
        }
    }
    // The control plane's last words (a goal aborted at shutdown) go out
    // before the ports close.
    while let Ok(msg) = from_control.try_recv() {
        ports.send(msg, &mut goals, &mut halts);
    }
}

fn open(settings: &IpcSettings) -> Result<(Node<ipc::Service>, Services<ipc::Service>), IpcError> {
    let node = NodeBuilder::new()
        .config(&node_config(&settings.prefix)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| IpcError::new("creating the daemon's node", e))?;
    // iceoryx2 leaves the domain's node registry writable by every user.
    visroad_ipc::keep_registry_private(&settings.prefix)?;
    let services = Services::open(&node)?;
    Ok((node, services))
}

struct Ports {
    goal: iceoryx2::port::server::Server<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>,
    halt: iceoryx2::port::server::Server<ipc::Service, HaltRequest, (), HaltResponse, ()>,
    estimate: iceoryx2::port::publisher::Publisher<ipc::Service, EstimateMsg, ()>,
    status: iceoryx2::port::publisher::Publisher<ipc::Service, StatusMsg, ()>,
}

impl Ports {
    fn create(s: &Services<ipc::Service>) -> Result<Self, IpcError> {
        Ok(Self {
            goal: s
                .goal
                .server_builder()
                .create()
                .map_err(|e| IpcError::new("goal server", e))?,
            halt: s
                .halt
                .server_builder()
                .create()
                .map_err(|e| IpcError::new("halt server", e))?,
            estimate: s
                .estimate
                .publisher_builder()
                .create()
                .map_err(|e| IpcError::new("estimate publisher", e))?,
            status: s
                .status
                .publisher_builder()
                .create()
                .map_err(|e| IpcError::new("status publisher", e))?,
        })
    }

    fn receive_goals(
        &self,
        settings: &IpcSettings,
        to_control: &SyncSender<FromIpc>,
        goals: &mut HashMap<Ticket, GoalRequest>,
        next_ticket: &mut Ticket,
    ) {
        loop {
            let req = match self.goal.receive() {
                Ok(Some(r)) => r,
                Ok(None) => return,
                Err(e) => {
                    tracing::warn!(?e, "goal receive failed");
                    return;
                }
            };
            let header = *req.user_header();
            let reject = |reason: RejectReason, why: &str| {
                tracing::info!(
                    request_id = header.request_id,
                    reason = reason.name(),
                    why,
                    "goal rejected"
                );
                let _ = req.send_copy(rejection(header.request_id, reason, why));
            };
            if let Err((reason, why)) = validate_goal(&header, req.payload(), &settings.limits) {
                reject(reason, &why);
                continue;
            }
            let ticket = *next_ticket;
            *next_ticket += 1;
            let goal = IncomingGoal {
                ticket,
                header,
                payload: req.payload().to_vec(),
            };
            match to_control.try_send(FromIpc::Goal(goal)) {
                Ok(()) => {
                    goals.insert(ticket, req);
                }
                Err(TrySendError::Full(_)) => {
                    reject(RejectReason::Busy, "control plane queue full")
                }
                Err(TrySendError::Disconnected(_)) => {
                    reject(RejectReason::Unavailable, "shutting down")
                }
            }
        }
    }

    fn receive_halts(
        &self,
        to_control: &SyncSender<FromIpc>,
        halts: &mut HashMap<Ticket, HaltActive>,
        next_ticket: &mut Ticket,
    ) {
        while let Ok(Some(req)) = self.halt.receive() {
            let request = *req.payload();
            let ticket = *next_ticket;
            *next_ticket += 1;
            if request.protocol_version != PROTOCOL_VERSION {
                let _ = req.send_copy(HaltResponse {
                    request_id: request.request_id,
                    halted: 0,
                    aborted_goal: 0,
                });
                continue;
            }
            // A halt is never refused for a full queue: it is tried until sent.
            if to_control
                .send(FromIpc::Halt {
                    ticket,
                    request_id: request.request_id,
                })
                .is_ok()
            {
                halts.insert(ticket, req);
            }
        }
    }

    fn send(
        &self,
        msg: ToIpc,
        goals: &mut HashMap<Ticket, GoalRequest>,
        halts: &mut HashMap<Ticket, HaltActive>,
    ) {
        match msg {
            ToIpc::Goal {
                ticket,
                response,
                last,
            } => {
                // A failed send means the client is gone; either way the request may end here.
                if let Some(req) = goals.get(&ticket)
                    && (req.send_copy(*response).is_err() || last)
                {
                    goals.remove(&ticket);
                }
            }
            ToIpc::Halt { ticket, response } => {
                if let Some(req) = halts.remove(&ticket) {
                    let _ = req.send_copy(response);
                }
            }
            ToIpc::Estimate(e) => {
                let _ = self.estimate.send_copy(e);
            }
            ToIpc::Status(s) => {
                let _ = self.status.send_copy(*s);
            }
        }
    }
}

/// The response that rejects a goal, saying why in words.
pub fn rejection(request_id: u64, reason: RejectReason, why: &str) -> GoalResponse {
    GoalResponse {
        request_id,
        event: GoalEvent::Rejected as u32,
        reason: reason as u32,
        detail: ReasonText::new(why),
        ..Default::default()
    }
}
