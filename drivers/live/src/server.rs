//! The server: the listening socket and its accepting thread, the state
//! the client threads share, and publishing.

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::channel::{ChannelId, ChannelSpec};

/// Messages a client's queue holds before it drops what comes next.
const CLIENT_QUEUE: usize = 256;
/// How often the accepting thread looks for a stop.
const ACCEPT_POLL: Duration = Duration::from_millis(20);

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error(
        "cannot listen on `{addr}`: {source} (expected a free HOST:PORT such as 127.0.0.1:8765)"
    )]
    Bind {
        addr: String,
        source: std::io::Error,
    },
    #[error("cannot start the live view's thread: {0}")]
    Thread(std::io::Error),
}

/// One message on its way to clients.
#[derive(Debug, Clone)]
pub(crate) struct Outgoing {
    pub channel: ChannelId,
    pub t_ns: u64,
    pub payload: Arc<[u8]>,
}

struct ClientSlot {
    id: u64,
    tx: SyncSender<Outgoing>,
}

/// What the accepting thread, the client threads and the publisher share.
pub(crate) struct Shared {
    pub channels: Vec<ChannelSpec>,
    pub name: String,
    pub session_id: String,
    pub stop: AtomicBool,
    /// Subscriptions per channel, over all clients.
    pub subscribers: Vec<AtomicUsize>,
    clients: Mutex<Vec<ClientSlot>>,
    latched: Mutex<Vec<Option<Outgoing>>>,
    dropped: AtomicU64,
    next_client: AtomicU64,
}

impl Shared {
    /// A new client's queue, registered so that it receives what is published.
    pub fn register(&self) -> (u64, std::sync::mpsc::Receiver<Outgoing>) {
        let (tx, rx) = sync_channel(CLIENT_QUEUE);
        let id = self.next_client.fetch_add(1, Ordering::Relaxed);
        lock(&self.clients).push(ClientSlot { id, tx });
        (id, rx)
    }

    pub fn unregister(&self, id: u64) {
        lock(&self.clients).retain(|c| c.id != id);
    }

    /// The last message of a latched channel, if one was published.
    pub fn latched(&self, channel: ChannelId) -> Option<Outgoing> {
        lock(&self.latched).get(channel as usize).cloned().flatten()
    }
}

/// A poisoned lock only means a client thread panicked; the data (a list
/// of queues, the latched messages) is still whole.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A running server; dropping it closes every connection and joins its threads.
pub struct Server {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

impl Server {
    /// Listens on `addr` (`host:port`; port 0 picks a free one) and serves
    /// `channels`, advertised with their index as id, under `name`.
    pub fn start(addr: &str, name: &str, channels: Vec<ChannelSpec>) -> Result<Self, LiveError> {
        let bind_err = |source| LiveError::Bind {
            addr: addr.to_string(),
            source,
        };
        let listener = TcpListener::bind(addr).map_err(bind_err)?;
        listener.set_nonblocking(true).map_err(bind_err)?;
        let local = listener.local_addr().map_err(bind_err)?;
        let session_id = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos().to_string())
            .unwrap_or_default();
        let shared = Arc::new(Shared {
            subscribers: channels.iter().map(|_| AtomicUsize::new(0)).collect(),
            latched: Mutex::new(vec![None; channels.len()]),
            channels,
            name: name.to_string(),
            session_id,
            stop: AtomicBool::new(false),
            clients: Mutex::new(Vec::new()),
            dropped: AtomicU64::new(0),
            next_client: AtomicU64::new(0),
        });
        let s = shared.clone();
        let accept = std::thread::Builder::new()
            .name("live-accept".into())
            .spawn(move || accept_loop(listener, s))
            .map_err(LiveError::Thread)?;
        tracing::info!(address = %local, "live view listening (Foxglove WebSocket)");
        Ok(Self {
            shared,
            addr: local,
            accept: Some(accept),
        })
    }

    /// The address the server listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The channels, in id order.
    pub fn channels(&self) -> &[ChannelSpec] {
        &self.shared.channels
    }

    /// Whether a message on `channel` would reach anyone now or later
    /// (a latched channel always keeps it), so that callers skip encoding
    /// what nobody watches.
    pub fn wanted(&self, channel: ChannelId) -> bool {
        let i = channel as usize;
        self.shared.channels.get(i).is_some_and(|c| c.latched)
            || self
                .shared
                .subscribers
                .get(i)
                .is_some_and(|n| n.load(Ordering::Relaxed) > 0)
    }

    /// Sends `payload` (encoded as the channel advertises) to every client
    /// subscribed to `channel`; a client whose queue is full misses it.
    pub fn publish(&self, channel: ChannelId, t_ns: u64, payload: Vec<u8>) {
        let Some(spec) = self.shared.channels.get(channel as usize) else {
            return;
        };
        let m = Outgoing {
            channel,
            t_ns,
            payload: payload.into(),
        };
        if spec.latched {
            lock(&self.shared.latched)[channel as usize] = Some(m.clone());
        }
        for c in lock(&self.shared.clients).iter() {
            if let Err(TrySendError::Full(_)) = c.tx.try_send(m.clone()) {
                let n = self.shared.dropped.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_power_of_two() {
                    tracing::warn!(
                        dropped = n,
                        "a live view client falls behind; messages dropped"
                    );
                }
            }
        }
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        lock(&self.shared.clients).len()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    let mut clients: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let s = shared.clone();
                match std::thread::Builder::new()
                    .name("live-client".into())
                    .spawn(move || crate::client::serve(stream, peer, s))
                {
                    Ok(t) => clients.push(t),
                    Err(e) => tracing::warn!(%peer, error = %e, "live view client refused"),
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::thread::sleep(ACCEPT_POLL),
            Err(e) => {
                tracing::warn!(error = %e, "live view: accept failed");
                std::thread::sleep(ACCEPT_POLL);
            }
        }
        clients.retain(|t| !t.is_finished());
    }
    for t in clients {
        let _ = t.join();
    }
}
