//! The server against a protocol client over loopback: the handshake,
//! the hello messages, subscriptions, latched channels and a client that
//! offers no subprotocol.

use std::net::TcpStream;
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest as _;
use tungstenite::http::HeaderValue;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};
use visroad_live::{ChannelSpec, SUBPROTOCOL, Server};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn server() -> Server {
    Server::start(
        "127.0.0.1:0",
        "test",
        vec![
            ChannelSpec::json("/a", "t.A", r#"{"type":"object"}"#),
            ChannelSpec::protobuf("/b", "t.B", &[1, 2, 3]).latched(),
        ],
    )
    .unwrap()
}

fn connect(server: &Server) -> Client {
    let mut req = format!("ws://{}/", server.local_addr())
        .into_client_request()
        .unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static(SUBPROTOCOL),
    );
    let (ws, resp) = tungstenite::connect(req).unwrap();
    assert_eq!(
        resp.headers().get("Sec-WebSocket-Protocol").unwrap(),
        SUBPROTOCOL
    );
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    ws
}

fn json(ws: &mut Client) -> serde_json::Value {
    match ws.read().unwrap() {
        Message::Text(t) => serde_json::from_str(t.as_str()).unwrap(),
        other => panic!("expected text, got {other:?}"),
    }
}

fn binary(ws: &mut Client) -> Vec<u8> {
    loop {
        match ws.read().unwrap() {
            Message::Binary(b) => return b.to_vec(),
            Message::Text(t) => panic!("expected data, got {t}"),
            _ => {}
        }
    }
}

fn subscribe(ws: &mut Client, id: u32, channel: u32) {
    let req =
        serde_json::json!({"op": "subscribe", "subscriptions": [{"id": id, "channelId": channel}]});
    ws.send(Message::text(req.to_string())).unwrap();
}

/// Publishes on `channel` until a subscription has reached the server.
fn wait_wanted(server: &Server, channel: u32) {
    let t0 = Instant::now();
    while !server.wanted(channel) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "subscription never arrived"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_client_hears_server_info_and_every_channel_then_gets_what_it_subscribed_to() {
    let server = server();
    let mut ws = connect(&server);
    let info = json(&mut ws);
    assert_eq!(info["op"], "serverInfo");
    assert_eq!(info["name"], "test");
    let adv = json(&mut ws);
    assert_eq!(adv["op"], "advertise");
    let ch = adv["channels"].as_array().unwrap();
    assert_eq!(ch.len(), 2);
    assert_eq!(ch[0]["topic"], "/a");
    assert_eq!(ch[0]["schemaEncoding"], "jsonschema");
    assert_eq!(ch[1]["schema"], "AQID");
    assert!(!server.wanted(0), "nobody subscribed yet");
    subscribe(&mut ws, 7, 0);
    wait_wanted(&server, 0);
    server.publish(0, 42, br#"{"x":1}"#.to_vec());
    let m = binary(&mut ws);
    assert_eq!(m[0], 1);
    assert_eq!(u32::from_le_bytes(m[1..5].try_into().unwrap()), 7);
    assert_eq!(u64::from_le_bytes(m[5..13].try_into().unwrap()), 42);
    assert_eq!(&m[13..], br#"{"x":1}"#);
    let unsub = serde_json::json!({"op": "unsubscribe", "subscriptionIds": [7]});
    ws.send(Message::text(unsub.to_string())).unwrap();
    let t0 = Instant::now();
    while server.wanted(0) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "unsubscribe never arrived"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(server.clients(), 1);
}

#[test]
fn a_latched_message_reaches_a_client_that_subscribes_later() {
    let server = server();
    assert!(
        server.wanted(1),
        "a latched channel keeps what is published"
    );
    server.publish(1, 5, vec![9, 9]);
    let mut ws = connect(&server);
    json(&mut ws);
    json(&mut ws);
    subscribe(&mut ws, 0, 1);
    let m = binary(&mut ws);
    assert_eq!(&m[13..], &[9, 9]);
}

#[test]
fn bad_requests_get_a_status_and_the_connection_stays() {
    let server = server();
    let mut ws = connect(&server);
    json(&mut ws);
    json(&mut ws);
    subscribe(&mut ws, 0, 99);
    let s = json(&mut ws);
    assert_eq!(s["op"], "status");
    assert!(
        s["message"].as_str().unwrap().contains("no such channel"),
        "{s}"
    );
    ws.send(Message::text("not json")).unwrap();
    let s = json(&mut ws);
    assert!(
        s["message"].as_str().unwrap().contains("not understood"),
        "{s}"
    );
    subscribe(&mut ws, 1, 0);
    wait_wanted(&server, 0);
    server.publish(0, 1, b"{}".to_vec());
    assert_eq!(&binary(&mut ws)[13..], b"{}");
}

#[test]
fn a_client_without_the_subprotocol_is_refused_and_one_that_leaves_is_forgotten() {
    let server = server();
    let err = tungstenite::connect(format!("ws://{}/", server.local_addr())).unwrap_err();
    match err {
        tungstenite::Error::Http(resp) => assert_eq!(resp.status(), 400),
        other => panic!("expected an HTTP refusal, got {other}"),
    }
    let mut ws = connect(&server);
    json(&mut ws);
    subscribe(&mut ws, 0, 0);
    wait_wanted(&server, 0);
    drop(ws);
    let t0 = Instant::now();
    while server.clients() > 0 || server.wanted(0) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "the client was never dropped"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}
