//! A protocol client for a look at a live view without the Foxglove app:
//! connects, subscribes to every channel (or to the TOPICs given), and
//! after SECONDS prints each topic's schema, message count, rate and
//! bandwidth.
//!
//! `cargo run --release -p visroad-live --example subscribe -- ws://127.0.0.1:8765 10 [TOPIC...]`

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use tungstenite::Message;
use tungstenite::client::IntoClientRequest as _;
use tungstenite::http::HeaderValue;
use tungstenite::stream::MaybeTlsStream;
use visroad_live::SUBPROTOCOL;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let url = args.next().unwrap_or_else(|| "ws://127.0.0.1:8765".into());
    let seconds: f64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| format!("SECONDS must be a number, got `{s}`"))?,
        None => 10.0,
    };
    let only: Vec<String> = args.collect();
    let mut req = url.as_str().into_client_request()?;
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static(SUBPROTOCOL),
    );
    let (mut ws, _) = tungstenite::connect(req).map_err(|e| format!("connecting to {url}: {e}"))?;
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(100)))?;
    }
    // topic and schema by subscription id (= channel id), then count and bytes.
    let mut channels: BTreeMap<u32, (String, String, u64, u64)> = BTreeMap::new();
    let t0 = Instant::now();
    let mut started = None;
    while t0.elapsed().as_secs_f64() < seconds + 5.0 {
        if started.is_some_and(|s: Instant| s.elapsed().as_secs_f64() >= seconds) {
            break;
        }
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str())?;
                if v["op"] == "advertise" {
                    let mut subs = Vec::new();
                    for c in v["channels"].as_array().into_iter().flatten() {
                        let id = c["id"].as_u64().unwrap_or(0) as u32;
                        let name = |k: &str| c[k].as_str().unwrap_or("?").to_string();
                        let topic = name("topic");
                        if !only.is_empty() && !only.contains(&topic) {
                            continue;
                        }
                        channels.insert(id, (topic, name("schemaName"), 0, 0));
                        subs.push(serde_json::json!({"id": id, "channelId": id}));
                    }
                    let req = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                    ws.send(Message::text(req.to_string()))?;
                    started = Some(Instant::now());
                }
            }
            Ok(Message::Binary(b)) if b.len() >= 13 && b[0] == visroad_live::MESSAGE_DATA => {
                let sub = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
                if let Some(c) = channels.get_mut(&sub) {
                    c.2 += 1;
                    c.3 += (b.len() - 13) as u64;
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => return Err(format!("{url}: {e}").into()),
        }
    }
    let secs = started.map_or(0.0, |s| s.elapsed().as_secs_f64()).max(1e-9);
    println!(
        "{:<20} {:<28} {:>8} {:>8} {:>10}",
        "topic", "schema", "messages", "per s", "KB/s"
    );
    let mut total = 0;
    for (topic, schema, n, bytes) in channels.values() {
        total += bytes;
        println!(
            "{topic:<20} {schema:<28} {n:>8} {:>8.1} {:>10.1}",
            *n as f64 / secs,
            *bytes as f64 / secs / 1e3
        );
    }
    println!("{secs:.1} s, {:.1} KB/s in all", total as f64 / secs / 1e3);
    Ok(())
}
