//! One client's thread: the handshake (the client must offer the
//! protocol's subprotocol), `serverInfo` and `advertise`, then a loop that
//! reads the client's requests and writes what it subscribed to.

use std::collections::HashMap;
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::Duration;

use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::http::{HeaderValue, StatusCode};
use tungstenite::{Message, WebSocket};

use crate::channel::ChannelId;
use crate::protocol::{self, ClientOp, SUBPROTOCOL};
use crate::server::{Outgoing, Shared};

/// Longest wait for a client's request before the queue is served again.
const POLL: Duration = Duration::from_millis(10);
/// A client that takes longer than this for a handshake or a write is dropped.
const STALL: Duration = Duration::from_secs(5);

type Ws = WebSocket<TcpStream>;

/// Serves one connection until it closes, fails or the server stops.
pub(crate) fn serve(stream: TcpStream, peer: SocketAddr, shared: Arc<Shared>) {
    let _ = stream.set_nodelay(true);
    if stream.set_read_timeout(Some(STALL)).is_err()
        || stream.set_write_timeout(Some(STALL)).is_err()
    {
        return;
    }
    let mut ws = match tungstenite::accept_hdr(stream, offers_subprotocol) {
        Ok(ws) => ws,
        Err(e) => {
            tracing::info!(%peer, error = %e, "live view handshake failed");
            return;
        }
    };
    if ws.get_ref().set_read_timeout(Some(POLL)).is_err() {
        return;
    }
    let (id, rx) = shared.register();
    tracing::info!(%peer, "live view client connected");
    let mut subs = Subscriptions::default();
    let why = run(&mut ws, &shared, &rx, &mut subs);
    shared.unregister(id);
    subs.clear(&shared);
    let _ = ws.close(None);
    let _ = ws.flush();
    tracing::info!(%peer, why, "live view client gone");
}

fn offers_subprotocol(req: &Request, mut resp: Response) -> Result<Response, ErrorResponse> {
    let offered = req
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL);
    if !offered {
        let mut e = ErrorResponse::new(Some(format!(
            "this server speaks the WebSocket subprotocol {SUBPROTOCOL} only"
        )));
        *e.status_mut() = StatusCode::BAD_REQUEST;
        return Err(e);
    }
    resp.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static(SUBPROTOCOL),
    );
    Ok(resp)
}

/// The client's subscriptions: channel to subscription id (the protocol
/// allows one per channel).
#[derive(Default)]
struct Subscriptions {
    by_channel: HashMap<ChannelId, u32>,
}

impl Subscriptions {
    fn clear(&mut self, shared: &Shared) {
        for (ch, _) in self.by_channel.drain() {
            shared.subscribers[ch as usize].fetch_sub(1, Ordering::Relaxed);
        }
    }
}

fn run(
    ws: &mut Ws,
    shared: &Shared,
    rx: &Receiver<Outgoing>,
    subs: &mut Subscriptions,
) -> &'static str {
    let hello = [
        protocol::server_info(&shared.name, &shared.session_id),
        protocol::advertise(&shared.channels),
    ];
    for text in hello {
        if ws.send(Message::text(text)).is_err() {
            return "write failed";
        }
    }
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            return "server stopping";
        }
        match ws.read() {
            Ok(Message::Text(t)) => {
                if let Err(why) = request(ws, shared, subs, t.as_str()) {
                    return why;
                }
            }
            Ok(Message::Close(_)) => return "closed by the client",
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return "connection lost",
        }
        loop {
            match rx.try_recv() {
                Ok(m) => {
                    if let Some(&sub) = subs.by_channel.get(&m.channel) {
                        let frame = protocol::message_data(sub, m.t_ns, &m.payload);
                        if ws.write(Message::binary(frame)).is_err() {
                            return "write failed";
                        }
                    }
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return "server stopping",
            }
        }
        match ws.flush() {
            Ok(()) => {}
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(_) => return "write failed",
        }
    }
}

/// Acts on one text request; `Err` ends the connection.
fn request(
    ws: &mut Ws,
    shared: &Shared,
    subs: &mut Subscriptions,
    text: &str,
) -> Result<(), &'static str> {
    let op = match serde_json::from_str::<ClientOp>(text) {
        Ok(op) => op,
        Err(e) => {
            let msg = format!(
                "request not understood ({e}); this server takes subscribe and unsubscribe"
            );
            return ws
                .send(Message::text(protocol::status(1, &msg)))
                .map_err(|_| "write failed");
        }
    };
    match op {
        ClientOp::Subscribe { subscriptions } => {
            for s in subscriptions {
                let known = (s.channel_id as usize) < shared.channels.len();
                if !known || subs.by_channel.contains_key(&s.channel_id) {
                    let msg = format!(
                        "subscription {} to channel {} refused: {}",
                        s.id,
                        s.channel_id,
                        if known {
                            "already subscribed"
                        } else {
                            "no such channel"
                        }
                    );
                    ws.send(Message::text(protocol::status(1, &msg)))
                        .map_err(|_| "write failed")?;
                    continue;
                }
                subs.by_channel.insert(s.channel_id, s.id);
                shared.subscribers[s.channel_id as usize].fetch_add(1, Ordering::Relaxed);
                if let Some(m) = shared.latched(s.channel_id) {
                    let frame = protocol::message_data(s.id, m.t_ns, &m.payload);
                    ws.send(Message::binary(frame))
                        .map_err(|_| "write failed")?;
                }
            }
        }
        ClientOp::Unsubscribe { subscription_ids } => {
            subs.by_channel.retain(|ch, id| {
                let gone = subscription_ids.contains(id);
                if gone {
                    shared.subscribers[*ch as usize].fetch_sub(1, Ordering::Relaxed);
                }
                !gone
            });
        }
    }
    Ok(())
}
