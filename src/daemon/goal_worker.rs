//! Goal requests to goal angles, on a thread of their own: an image goal
//! runs the front end and the model (hundreds of milliseconds), which the
//! control task must never wait for, since it is the one that halts the
//! arm. Every goal, joint goals too, goes through this one queue, so goals
//! reach the control plane in the order they arrived (the newest preempts).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::time::Duration;

use tokio::sync::mpsc;
use visroad_ipc::{GoalLimits, RejectReason, validate_goal};

use super::control_core::{Goal, Input};
use super::goal_input::{Refusal, goal_angles};
use super::health::Heartbeat;
use super::ipc_server::IncomingGoal;
use crate::config::Config;
use crate::learn::Model;
use crate::learn::gating::Rule;

/// How often the worker looks at its stop flag while idle.
const IDLE: Duration = Duration::from_millis(50);

/// What the worker needs besides its queues.
pub struct GoalWorker {
    pub model: Arc<Model>,
    /// The model's configuration (its front end) and this run's (limits).
    pub model_cfg: Config,
    pub cfg: Config,
    pub limits: GoalLimits,
    /// Which image goals' estimates may be acted on.
    pub rule: Rule,
}

impl GoalWorker {
    /// The control plane's input for one request.
    pub fn resolve(&self, g: &IncomingGoal) -> Input {
        let refused = |refusal: Refusal| Input::GoalRefused {
            ticket: g.ticket,
            request_id: g.header.request_id,
            refusal,
        };
        let valid = match validate_goal(&g.header, &g.payload, &self.limits) {
            Ok(v) => v,
            Err((reason, why)) => return refused(Refusal::new(reason, why)),
        };
        match goal_angles(&valid, &self.model, &self.model_cfg, &self.cfg, &self.rule) {
            Ok(angles) => Input::Goal(Goal {
                ticket: g.ticket,
                request_id: g.header.request_id,
                angles,
            }),
            Err(r) => refused(r),
        }
    }

    /// Runs until `stop` is set or the queue closes.
    pub fn run(
        self,
        goals: Receiver<IncomingGoal>,
        out: mpsc::Sender<Input>,
        stop: Arc<AtomicBool>,
        heartbeat: Heartbeat,
    ) {
        while !stop.load(Ordering::Relaxed) {
            heartbeat.beat();
            match goals.recv_timeout(IDLE) {
                Ok(g) => {
                    let input = {
                        let _span =
                            tracing::info_span!("goal", request_id = g.header.request_id).entered();
                        self.resolve(&g)
                    };
                    if out.blocking_send(input).is_err() {
                        return;
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    }
}

/// Queues `g` for the worker; a full or closed queue refuses it at once.
pub fn submit(queue: &SyncSender<IncomingGoal>, g: IncomingGoal) -> Option<Input> {
    let (ticket, request_id) = (g.ticket, g.header.request_id);
    let why = match queue.try_send(g) {
        Ok(()) => return None,
        Err(TrySendError::Full(_)) => "the goal queue is full",
        Err(TrySendError::Disconnected(_)) => "the goal worker has stopped",
    };
    Some(Input::GoalRefused {
        ticket,
        request_id,
        refusal: Refusal::new(RejectReason::Busy, why),
    })
}
