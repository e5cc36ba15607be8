//! The live view of `daemon --sim`: a Foxglove WebSocket client connects,
//! subscribes to every advertised channel and decodes a message from each,
//! while a goal is executed so that goals, plans and the arm move.

use std::collections::BTreeMap;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use prost::Message as _;
use tungstenite::client::IntoClientRequest as _;
use tungstenite::http::HeaderValue;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};
use visroad::record::foxglove::{
    CameraCalibration, CompressedImage, FrameTransforms, JointStates, PointCloud, SceneUpdate,
};
use visroad_live::SUBPROTOCOL;
use zune_jpeg::zune_core::bytestream::ZCursor;

use crate::common::sim_daemon::{SimDaemon, events, follow, unseen_configuration};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(addr: std::net::SocketAddr) -> Client {
    let mut req = format!("ws://{addr}/").into_client_request().unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        HeaderValue::from_static(SUBPROTOCOL),
    );
    let (ws, _) = tungstenite::connect(req).unwrap();
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    ws
}

fn text(ws: &mut Client) -> serde_json::Value {
    loop {
        match ws.read() {
            Ok(Message::Text(t)) => return serde_json::from_str(t.as_str()).unwrap(),
            Ok(_) => {}
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => panic!("live view connection: {e}"),
        }
    }
}

/// Decodes `payload` as `schema` says and checks what it holds; the
/// description of the message, or why it is wrong.
fn check(schema: &str, topic: &str, payload: &[u8]) -> Result<String, String> {
    let e = |e: prost::DecodeError| e.to_string();
    match schema {
        "foxglove.CompressedImage" => {
            let m = CompressedImage::decode(payload).map_err(e)?;
            // The simulator's 640x480 at image_scale 2.
            let ((w, h), lit) = match m.format.as_str() {
                "jpeg" => {
                    let mut jpeg = zune_jpeg::JpegDecoder::new(ZCursor::new(&m.data));
                    jpeg.decode().map_err(|e| e.to_string())?;
                    (jpeg.dimensions().ok_or("no JPEG frame header")?, None)
                }
                "png" => {
                    let mut png = png::Decoder::new(std::io::Cursor::new(&m.data))
                        .read_info()
                        .map_err(|e| e.to_string())?;
                    let mut px = vec![0; png.output_buffer_size().ok_or("PNG too large")?];
                    let info = png.next_frame(&mut px).map_err(|e| e.to_string())?;
                    let lit = px.iter().filter(|&&v| v > 127).count();
                    ((info.width as usize, info.height as usize), Some(lit))
                }
                other => return Err(format!("format {other}")),
            };
            let is_mask = topic.ends_with("silhouette");
            let right_kind = if is_mask {
                m.format == "png"
            } else {
                m.format == "jpeg"
            };
            let what = format!(
                "{w}x{h} {}{}",
                m.format,
                lit.map(|n| format!(", {n} lit")).unwrap_or_default()
            );
            (right_kind && (w, h) == (320, 240) && lit != Some(0))
                .then(|| what.clone())
                .ok_or(what)
        }
        "foxglove.JointStates" => {
            let m = JointStates::decode(payload).map_err(e)?;
            (m.joints.len() == 6)
                .then(|| format!("{} joints", m.joints.len()))
                .ok_or(format!("{m:?}"))
        }
        "foxglove.SceneUpdate" => {
            let m = SceneUpdate::decode(payload).map_err(e)?;
            let points = m
                .entities
                .first()
                .and_then(|x| x.lines.first())
                .map(|l| l.points.len());
            (points == Some(5))
                .then(|| format!("{} line points", 5))
                .ok_or(format!("{m:?}"))
        }
        "foxglove.PointCloud" => {
            let m = PointCloud::decode(payload).map_err(e)?;
            let n = m.data.len() / m.point_stride.max(1) as usize;
            (m.point_stride == 12 && n > 10)
                .then(|| format!("{n} points"))
                .ok_or(format!("stride {} {n} points", m.point_stride))
        }
        "foxglove.FrameTransforms" => {
            let m = FrameTransforms::decode(payload).map_err(e)?;
            (m.transforms.len() == 2)
                .then(|| format!("{} transforms", m.transforms.len()))
                .ok_or(format!("{m:?}"))
        }
        "foxglove.CameraCalibration" => {
            let m = CameraCalibration::decode(payload).map_err(e)?;
            (m.width == 640 && m.k.len() == 9)
                .then(|| format!("{}x{}", m.width, m.height))
                .ok_or(format!("{m:?}"))
        }
        _ => {
            let v: serde_json::Value =
                serde_json::from_slice(payload).map_err(|e| e.to_string())?;
            let ok = match topic {
                "/estimate" => v["angles_deg"].as_array().is_some_and(|a| a.len() == 3),
                "/goal" => v["event"].is_string(),
                "/plan" => v["waypoints_deg"].as_array().is_some_and(|a| !a.is_empty()),
                "/status" => v["arm"].is_string(),
                _ => false,
            };
            ok.then(|| v.to_string().chars().take(60).collect())
                .ok_or(v.to_string())
        }
    }
}

#[test]
fn a_foxglove_client_subscribes_to_every_live_channel_and_decodes_each() {
    let d = SimDaemon::start("live", &[(r#"address = """#, r#"address = "127.0.0.1:0""#)]);
    let addr = d.daemon.live_addr().expect("live.address is set");
    let mut ws = connect(addr);
    let info = text(&mut ws);
    assert_eq!(info["op"], "serverInfo");
    let adv = text(&mut ws);
    assert_eq!(adv["op"], "advertise");
    let mut channels = BTreeMap::new();
    let mut subscriptions = Vec::new();
    for c in adv["channels"].as_array().unwrap() {
        let id = c["id"].as_u64().unwrap() as u32;
        channels.insert(
            id,
            (
                c["topic"].as_str().unwrap().to_string(),
                c["schemaName"].as_str().unwrap().to_string(),
            ),
        );
        subscriptions.push(serde_json::json!({"id": id + 100, "channelId": id}));
    }
    assert!(channels.len() >= 15, "{channels:?}");
    let req = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
    ws.send(Message::text(req.to_string())).unwrap();

    // A goal, so that plans, goal responses and readings of a moving arm flow.
    let goal = d.goal(1, &unseen_configuration(&d.cfg, 8));
    let mut decoded: BTreeMap<String, String> = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(90);
    while decoded.len() < channels.len() {
        assert!(
            Instant::now() < deadline,
            "within 90 s only {decoded:?} of {channels:?}"
        );
        let m = match ws.read() {
            Ok(Message::Binary(b)) => b,
            Ok(_) => continue,
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {
                continue;
            }
            Err(e) => panic!("live view connection: {e}"),
        };
        assert_eq!(m[0], 1, "a message-data frame");
        let sub = u32::from_le_bytes(m[1..5].try_into().unwrap());
        let (topic, schema) = &channels[&(sub - 100)];
        let t_ns = u64::from_le_bytes(m[5..13].try_into().unwrap());
        assert!(t_ns > 0, "{topic}: a timestamp");
        match check(schema, topic, &m[13..]) {
            Ok(what) => {
                decoded.entry(topic.clone()).or_insert(what);
            }
            // The first silhouettes may be empty while the arm is still;
            // anything else wrong is wrong.
            Err(why) if why.ends_with(", 0 lit") => {}
            Err(why) => panic!("{topic} ({schema}): {why}"),
        }
    }
    eprintln!("{decoded:#?}");
    assert_eq!(
        events(&follow(&goal)).last(),
        Some(&visroad_ipc::GoalEvent::Done)
    );
}
