//! The protocol's messages: the JSON ones the server sends and reads, and
//! the binary message-data frame.

use serde::Deserialize;

use crate::channel::{ChannelId, ChannelSpec};

/// The WebSocket subprotocol a client must offer.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Opcode of a binary message-data frame (server to client).
pub const MESSAGE_DATA: u8 = 0x01;

/// `serverInfo`: sent first on every connection.
pub fn server_info(name: &str, session_id: &str) -> String {
    serde_json::json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "sessionId": session_id,
    })
    .to_string()
}

/// `advertise`: every channel, with its index as id.
pub fn advertise(channels: &[ChannelSpec]) -> String {
    let channels: Vec<_> = channels
        .iter()
        .enumerate()
        .map(|(i, c)| c.advertisement(i as ChannelId))
        .collect();
    serde_json::json!({ "op": "advertise", "channels": channels }).to_string()
}

/// `status`: a message for the client's user (level 0 info, 1 warning, 2 error).
pub fn status(level: u8, message: &str) -> String {
    serde_json::json!({ "op": "status", "level": level, "message": message }).to_string()
}

/// One subscription of a `subscribe` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Subscription {
    pub id: u32,
    pub channel_id: ChannelId,
}

/// What a client sends that this server acts on.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
pub enum ClientOp {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    #[serde(rename_all = "camelCase")]
    Unsubscribe {
        subscription_ids: Vec<u32>,
    },
}

/// A message-data frame: opcode, subscription id, timestamp, payload.
pub fn message_data(subscription: u32, t_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(13 + payload.len());
    out.push(MESSAGE_DATA);
    out.extend_from_slice(&subscription.to_le_bytes());
    out.extend_from_slice(&t_ns.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn client_ops_parse_as_the_spec_writes_them() {
        let s: ClientOp = serde_json::from_str(
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#,
        )
        .unwrap();
        assert_eq!(
            s,
            ClientOp::Subscribe {
                subscriptions: vec![
                    Subscription {
                        id: 0,
                        channel_id: 3
                    },
                    Subscription {
                        id: 1,
                        channel_id: 5
                    }
                ]
            }
        );
        let u: ClientOp =
            serde_json::from_str(r#"{"op":"unsubscribe","subscriptionIds":[0,1]}"#).unwrap();
        assert_eq!(
            u,
            ClientOp::Unsubscribe {
                subscription_ids: vec![0, 1]
            }
        );
        assert!(serde_json::from_str::<ClientOp>(r#"{"op":"getParameters"}"#).is_err());
    }

    #[test]
    fn message_data_is_little_endian_after_the_opcode() {
        let m = message_data(0x0102_0304, 0x1122_3344_5566_7788, b"xy");
        assert_eq!(m[0], 1);
        assert_eq!(&m[1..5], &[4, 3, 2, 1]);
        assert_eq!(&m[5..13], &0x1122_3344_5566_7788u64.to_le_bytes());
        assert_eq!(&m[13..], b"xy");
    }
}
