//! A server of the Foxglove WebSocket protocol, v1 (subprotocol
//! `foxglove.websocket.v1`), so that the Foxglove app, or any client of the
//! protocol, watches a running program live.
//!
//! The subset served is what a data source needs: `serverInfo` and
//! `advertise` on connection, `subscribe` and `unsubscribe` from the client,
//! and binary message data on each subscription. A channel may be
//! *latched*: its last message is kept and sent to every new subscriber, for
//! data published once or rarely (calibration, a roadmap, the current plan).
//!
//! One thread accepts connections, one thread serves each client; a slow
//! client loses messages from its own bounded queue and never holds up the
//! publisher or the other clients.

mod channel;
mod client;
mod protocol;
mod server;

pub use channel::{ChannelId, ChannelSpec, SchemaData};
pub use protocol::{MESSAGE_DATA, SUBPROTOCOL};
pub use server::{LiveError, Server};
