//! The client side of the daemon's IPC, shared by `visroad goal`, `watch`,
//! `halt`, the benchmark, the demo and the end-to-end tests: a node in the
//! deployment's iceoryx2 domain, goal requests built from angles or frame
//! pairs, and their streamed responses.
//!
//! A goal can take minutes, so a client following one has no deadline of
//! its own while the daemon lives ([`GoalWatch`]). It watches the daemon
//! twice: iceoryx2's liveness of the server's node (a file lock the kernel
//! drops with the process, so a `kill -9` is seen within
//! [`LIVENESS_CHECK`]), and the status the daemon publishes every 0.25 s
//! through its control plane and IPC thread (silence means it is hung).

use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use visroad_camera::{GrayImage, Picture, RgbImage};
use visroad_ipc::{
    EstimateMsg, GoalKind, GoalRequestHeader, GoalResponse, HaltRequest, HaltResponse, ImageDesc,
    IpcError, MAX_JOINTS, PROTOCOL_VERSION, PixelCode, Services, StatusMsg, node_config,
};

/// How often a waiting client looks for a response.
const POLL: Duration = Duration::from_millis(1);
/// How often a client following a goal checks that the daemon's process lives.
pub const LIVENESS_CHECK: Duration = Duration::from_millis(100);

/// A client node and the daemon's services.
pub struct IpcClient {
    node: Node<ipc::Service>,
    services: Services<ipc::Service>,
    prefix: String,
}

/// A goal sent, and the stream of its responses.
pub struct GoalStream {
    pending: PendingResponse<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>,
    _client: Client<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>,
    /// The nodes serving goals when it was sent: the daemon's.
    servers: Vec<UniqueNodeId>,
}

/// Why a client following a goal stopped before its last response.
#[derive(Debug, thiserror::Error)]
pub enum WaitError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(
        "the visroad daemon serving IPC domain `{prefix}` is gone: its process ended (killed or crashed) before the goal's last answer, so the goal's outcome is unknown; check where the arm is and restart the daemon"
    )]
    DaemonGone { prefix: String },
    #[error(
        "the visroad daemon serving IPC domain `{prefix}` has sent neither a goal response nor its status for {:.1} s: it is hung, so the goal's outcome is unknown (`visroad halt` stops the arm)",
        silent.as_secs_f64()
    )]
    DaemonSilent { prefix: String, silent: Duration },
    #[error(
        "the visroad daemon serving IPC domain `{prefix}` ended the goal without a last answer (Done, Aborted or Rejected)"
    )]
    Dropped { prefix: String },
}

/// A goal followed for as long as the daemon lives and speaks.
pub struct GoalWatch<'c> {
    client: &'c IpcClient,
    stream: GoalStream,
    status: Subscriber<ipc::Service, StatusMsg, ()>,
    silence_limit: Duration,
    last_sign: Instant,
    last_check: Instant,
}

/// A header for a joint goal (learned joints, degrees).
pub fn joint_goal(request_id: u64, q: &[f64]) -> GoalRequestHeader {
    let n = q.len().min(MAX_JOINTS);
    let mut h = GoalRequestHeader {
        protocol_version: PROTOCOL_VERSION,
        kind: GoalKind::Joints as u32,
        request_id,
        n_joints: q.len() as u32,
        ..Default::default()
    };
    h.goal_deg[..n].copy_from_slice(&q[..n]);
    h
}

/// An image a goal request can carry.
pub trait GoalImage {
    fn code(&self) -> PixelCode;
    fn width(&self) -> u32;
    fn height(&self) -> u32;
    fn pixels(&self) -> &[u8];
}

/// The impl for an image type that is always one pixel code.
macro_rules! goal_image {
    ($image:ty, $code:expr) => {
        impl GoalImage for $image {
            fn code(&self) -> PixelCode {
                $code
            }
            fn width(&self) -> u32 {
                <$image>::width(self)
            }
            fn height(&self) -> u32 {
                <$image>::height(self)
            }
            fn pixels(&self) -> &[u8] {
                <$image>::pixels(self)
            }
        }
    };
}

goal_image!(GrayImage, PixelCode::Gray8);
goal_image!(RgbImage, PixelCode::Rgb8);

impl GoalImage for Picture {
    fn code(&self) -> PixelCode {
        match self {
            Picture::Gray(_) => PixelCode::Gray8,
            Picture::Rgb(_) => PixelCode::Rgb8,
        }
    }
    fn width(&self) -> u32 {
        self.width()
    }
    fn height(&self) -> u32 {
        self.height()
    }
    fn pixels(&self) -> &[u8] {
        self.bytes()
    }
}

/// A header and payload for an image goal: two gray or colour frames.
pub fn image_goal<I: GoalImage + ?Sized>(
    request_id: u64,
    pair: [&I; 2],
) -> (GoalRequestHeader, Vec<u8>) {
    let mut h = GoalRequestHeader {
        protocol_version: PROTOCOL_VERSION,
        kind: GoalKind::Images as u32,
        request_id,
        ..Default::default()
    };
    let mut payload = Vec::with_capacity(2 * pair[0].pixels().len());
    for (c, img) in pair.iter().enumerate() {
        h.images[c] = ImageDesc {
            width: img.width(),
            height: img.height(),
            pixel_format: img.code() as u32,
            byte_len: img.pixels().len() as u32,
        };
        payload.extend_from_slice(img.pixels());
    }
    (h, payload)
}

/// A request id unlikely to collide with another client's.
pub fn fresh_request_id() -> u64 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    (u64::from(std::process::id()) << 40) ^ t
}

impl IpcClient {
    /// A node in domain `prefix` (`daemon.ipc_prefix`) with the daemon's services.
    pub fn connect(prefix: &str) -> Result<Self, IpcError> {
        let node = NodeBuilder::new()
            .config(&node_config(prefix)?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| IpcError::new("creating a client node", e))?;
        let services = Services::open(&node)?;
        Ok(Self {
            node,
            services,
            prefix: prefix.to_string(),
        })
    }

    /// Sends a goal; `Ok(None)` when no daemon serves goals in this domain.
    pub fn send_goal(
        &self,
        header: GoalRequestHeader,
        payload: &[u8],
    ) -> Result<Option<GoalStream>, IpcError> {
        let client = self
            .services
            .goal
            .client_builder()
            .initial_max_slice_len(payload.len().max(1))
            .create()
            .map_err(|e| IpcError::new("creating a goal client", e))?;
        let mut request = client
            .loan_slice_uninit(payload.len())
            .map_err(|e| IpcError::new("loaning a goal request", e))?;
        *request.user_header_mut() = header;
        let pending = request
            .write_from_slice(payload)
            .send()
            .map_err(|e| IpcError::new("sending the goal", e))?;
        if pending.number_of_server_connections() == 0 {
            return Ok(None);
        }
        let mut servers = Vec::new();
        self.services.goal.dynamic_config().list_servers(|s| {
            servers.push(s.node_id);
            CallbackProgression::Continue
        });
        Ok(Some(GoalStream {
            pending,
            _client: client,
            servers,
        }))
    }

    /// Follows `stream` until its last response, for as long as the daemon
    /// lives and has not been silent (no response, no status) for
    /// `silence_limit`.
    pub fn watch(
        &self,
        stream: GoalStream,
        silence_limit: Duration,
    ) -> Result<GoalWatch<'_>, IpcError> {
        let now = Instant::now();
        Ok(GoalWatch {
            client: self,
            stream,
            status: self.status()?,
            silence_limit,
            last_sign: now,
            last_check: now,
        })
    }

    /// Whether one of the nodes in `ids` still runs. A node this user may
    /// not inspect counts as alive: only the silence limit can tell then.
    fn any_alive(&self, ids: &[UniqueNodeId]) -> Result<bool, IpcError> {
        let mut alive = false;
        for &id in ids {
            let state = Node::<ipc::Service>::state_of(self.node.config(), id)
                .map_err(|e| IpcError::new("checking that the daemon's process lives", e))?;
            alive |= matches!(
                state,
                Some(NodeState::Alive(_) | NodeState::Inaccessible(_) | NodeState::Undefined(_))
            );
        }
        Ok(alive)
    }

    /// Asks the daemon to halt; `Ok(None)` when it did not answer within `timeout`.
    pub fn halt(
        &self,
        request_id: u64,
        timeout: Duration,
    ) -> Result<Option<HaltResponse>, IpcError> {
        let client = self
            .services
            .halt
            .client_builder()
            .create()
            .map_err(|e| IpcError::new("creating a halt client", e))?;
        let pending = client
            .send_copy(HaltRequest {
                protocol_version: PROTOCOL_VERSION,
                request_id,
                ..Default::default()
            })
            .map_err(|e| IpcError::new("sending the halt", e))?;
        if pending.number_of_server_connections() == 0 {
            return Ok(None);
        }
        poll_until(timeout, || {
            pending
                .receive()
                .map(|r| r.map(|r| *r))
                .map_err(|e| IpcError::new("receiving the halt reply", e))
        })
    }

    /// A subscriber to the estimate stream.
    pub fn estimates(&self) -> Result<Subscriber<ipc::Service, EstimateMsg, ()>, IpcError> {
        self.services
            .estimate
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::new("subscribing to estimates", e))
    }

    /// A subscriber to the status (history 1: the latest arrives at once).
    pub fn status(&self) -> Result<Subscriber<ipc::Service, StatusMsg, ()>, IpcError> {
        self.services
            .status
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::new("subscribing to the status", e))
    }

    /// Lets iceoryx2 do its housekeeping while a client waits.
    pub fn wait(&self, d: Duration) -> bool {
        self.node.wait(d).is_ok()
    }
}

impl GoalStream {
    /// The next response; `Ok(None)` when none came within `timeout`.
    pub fn next(&self, timeout: Duration) -> Result<Option<GoalResponse>, IpcError> {
        poll_until(timeout, || self.try_next())
    }

    fn try_next(&self) -> Result<Option<GoalResponse>, IpcError> {
        self.pending
            .receive()
            .map(|r| r.map(|r| *r))
            .map_err(|e| IpcError::new("receiving a goal response", e))
    }
}

impl GoalWatch<'_> {
    /// The next response, however long it takes while the daemon lives
    /// and speaks.
    pub fn next_response(&mut self) -> Result<GoalResponse, WaitError> {
        let prefix = || self.client.prefix.clone();
        loop {
            if let Some(r) = self.stream.try_next()? {
                self.last_sign = Instant::now();
                return Ok(r);
            }
            while self
                .status
                .receive()
                .map_err(|e| IpcError::new("receiving the daemon's status", e))?
                .is_some()
            {
                self.last_sign = Instant::now();
            }
            let now = Instant::now();
            if now.duration_since(self.last_check) >= LIVENESS_CHECK {
                self.last_check = now;
                if !self.client.any_alive(&self.stream.servers)? {
                    return Err(WaitError::DaemonGone { prefix: prefix() });
                }
                if !self.stream.pending.is_connected() {
                    // The server sends its last response before it lets go of the request.
                    return match self.stream.try_next()? {
                        Some(r) => Ok(r),
                        None => Err(WaitError::Dropped { prefix: prefix() }),
                    };
                }
            }
            let silent = now.duration_since(self.last_sign);
            if silent >= self.silence_limit {
                return Err(WaitError::DaemonSilent {
                    prefix: prefix(),
                    silent,
                });
            }
            std::thread::sleep(POLL);
        }
    }
}

/// Polls `f` until it yields a value or `timeout` passes.
pub fn poll_until<T, E>(
    timeout: Duration,
    mut f: impl FnMut() -> Result<Option<T>, E>,
) -> Result<Option<T>, E> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = f()? {
            return Ok(Some(v));
        }
        if Instant::now() >= deadline {
            return Ok(None);
        }
        std::thread::sleep(POLL);
    }
}
