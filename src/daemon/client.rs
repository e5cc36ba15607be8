//! The client side of the daemon's IPC, shared by `visroad goal`, `watch`,
//! `halt`, the benchmark, the demo and the end-to-end tests: a node in the
//! deployment's iceoryx2 domain, goal requests built from angles or frame
//! pairs, and their streamed responses.

use std::time::{Duration, Instant};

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

/// A client node and the daemon's services.
pub struct IpcClient {
    node: Node<ipc::Service>,
    services: Services<ipc::Service>,
}

/// A goal sent, and the stream of its responses.
pub struct GoalStream {
    pending: PendingResponse<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>,
    _client: Client<ipc::Service, [u8], GoalRequestHeader, GoalResponse, ()>,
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
        Ok(Self { node, services })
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
        Ok(Some(GoalStream {
            pending,
            _client: client,
        }))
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
        poll_until(timeout, || {
            self.pending
                .receive()
                .map(|r| r.map(|r| *r))
                .map_err(|e| IpcError::new("receiving a goal response", e))
        })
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
