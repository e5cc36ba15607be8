//! The daemon's live view: a Foxglove WebSocket server ([`visroad_live`])
//! on `live.address`, fed by the estimator, serial and control threads
//! through a [`LiveFeed`] and encoded on a thread of its own, so that no
//! other thread waits on it. Images go out at most `live.image_hz` and only
//! while someone watches them; the rest as it happens.
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/cam0/image`, `/cam1/image` | `foxglove.CompressedImage` | the frames, shrunk by `live.image_scale`, JPEG |
//! | `/cam0/silhouette`, `/cam1/silhouette` | `foxglove.CompressedImage` (PNG) | the front end's silhouettes, shrunk alike |
//! | `/estimate` | `visroad.Estimate` (JSON) | every estimate with its σ |
//! | `/joints` | `foxglove.JointStates` | the controller's readings |
//! | `/arm`, `/arm/estimate` | `foxglove.SceneUpdate` | the arm as the controller reads it and as the cameras see it |
//! | `/goal`, `/plan`, `/status` | JSON (latched) | the last goal response, plan and status |
//! | `/roadmap` | `foxglove.PointCloud` (latched) | the roadmap's nodes at their tool tips |
//! | `/tf`, `/camN/calibration` | `foxglove.FrameTransforms`, `foxglove.CameraCalibration` (latched) | where the cameras are |

mod scene;

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use prost::Message as _;
use visroad_camera::clock::monotonic_ns;
use visroad_camera::{Frame, GrayImage};
use visroad_live::{ChannelId, ChannelSpec, Server};

use super::session::Event;
use crate::config::{ArmConfig, Config, LiveConfig};
use crate::plan::Roadmap;
use crate::record::cameras::camera_messages;
use crate::record::foxglove::{self, JointStates, Schema};
use crate::record::json_topics::{ESTIMATE, GOAL, JsonTopic, PLAN, STATUS};
use crate::record::{IMAGE_TOPICS, JOINTS_TOPIC, TF_TOPIC};

/// Items the live thread holds (a few images' worth; the rest is small).
const QUEUE: usize = 64;

/// The channels, in id order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
enum Ch {
    Image0,
    Image1,
    Silhouette0,
    Silhouette1,
    Estimate,
    Joints,
    Arm,
    ArmEstimate,
    Goal,
    Plan,
    Status,
    Roadmap,
    Tf,
    Calibration0,
    Calibration1,
}

impl Ch {
    fn id(self) -> ChannelId {
        self as ChannelId
    }
}

fn proto(topic: &str, s: &Schema) -> ChannelSpec {
    ChannelSpec::protobuf(topic, s.name, s.data)
}

fn json(t: &JsonTopic) -> ChannelSpec {
    ChannelSpec::json(t.topic, t.schema_name, t.schema)
}

/// Every channel, indexed by [`Ch`].
fn channels() -> Vec<ChannelSpec> {
    vec![
        proto(IMAGE_TOPICS[0], &foxglove::COMPRESSED_IMAGE),
        proto(IMAGE_TOPICS[1], &foxglove::COMPRESSED_IMAGE),
        proto("/cam0/silhouette", &foxglove::COMPRESSED_IMAGE),
        proto("/cam1/silhouette", &foxglove::COMPRESSED_IMAGE),
        json(&ESTIMATE),
        proto(JOINTS_TOPIC, &foxglove::JOINT_STATES),
        proto("/arm", &foxglove::SCENE_UPDATE),
        proto("/arm/estimate", &foxglove::SCENE_UPDATE),
        json(&GOAL).latched(),
        json(&PLAN).latched(),
        json(&STATUS).latched(),
        proto("/roadmap", &foxglove::POINT_CLOUD).latched(),
        proto(TF_TOPIC, &foxglove::FRAME_TRANSFORMS).latched(),
        proto("/cam0/calibration", &foxglove::CAMERA_CALIBRATION).latched(),
        proto("/cam1/calibration", &foxglove::CAMERA_CALIBRATION).latched(),
    ]
}

/// One thing to show.
#[derive(Debug)]
pub enum LiveItem {
    /// A frame pair and the silhouettes the front end made of it.
    Pair {
        frames: Box<[Frame; 2]>,
        masks: Box<[GrayImage; 2]>,
        t_ns: u64,
    },
    Event(Event),
}

/// The sending side, cheap to clone into every thread that shows something.
#[derive(Clone)]
pub struct LiveFeed {
    tx: SyncSender<LiveItem>,
    server: Arc<Server>,
    image_period_ns: u64,
    next_image_ns: Arc<AtomicU64>,
}

impl std::fmt::Debug for LiveFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveFeed")
            .field("address", &self.server.local_addr())
            .finish_non_exhaustive()
    }
}

impl LiveFeed {
    /// Queues `item`; a full queue drops it (the live view shows the newest).
    pub fn send(&self, item: LiveItem) {
        let _ = self.tx.try_send(item);
    }

    /// Whether a pair captured at `t_ns` should be shown: someone watches
    /// images or silhouettes and the last shown is `1 / live.image_hz` old.
    pub fn wants_pair(&self, t_ns: u64) -> bool {
        let watched = [Ch::Image0, Ch::Image1, Ch::Silhouette0, Ch::Silhouette1]
            .iter()
            .any(|c| self.server.wanted(c.id()));
        if !watched {
            return false;
        }
        let next = self.next_image_ns.load(Ordering::Relaxed);
        // The next slot one period on from this one (not from this pair),
        // so that pairs arriving late keep the average rate.
        let after = next.saturating_add(self.image_period_ns).max(t_ns);
        t_ns >= next
            && self
                .next_image_ns
                .compare_exchange(next, after, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
    }
}

/// The running live view: its server and encoding thread.
pub struct LiveView {
    server: Arc<Server>,
    thread: Option<JoinHandle<()>>,
}

impl LiveView {
    /// Starts the server on `cfg.live.address` with the cameras and the
    /// roadmap already published; the thread runs until every feed is gone.
    pub fn start(cfg: &Config, roadmap: &Roadmap) -> anyhow::Result<(Self, LiveFeed)> {
        let live = &cfg.live;
        let server = Arc::new(Server::start(&live.address, "visroad daemon", channels())?);
        let t0 = monotonic_ns();
        let (calibrations, poses) = camera_messages(t0, &cfg.cameras);
        for (ch, c) in [Ch::Calibration0, Ch::Calibration1]
            .iter()
            .zip(calibrations)
        {
            server.publish(ch.id(), t0, c.encode_to_vec());
        }
        server.publish(Ch::Tf.id(), t0, poses.encode_to_vec());
        server.publish(
            Ch::Roadmap.id(),
            t0,
            scene::roadmap_cloud(&cfg.arm, t0, roadmap),
        );
        let (tx, rx) = sync_channel(QUEUE);
        let feed = LiveFeed {
            tx,
            server: server.clone(),
            image_period_ns: (1e9 / live.image_hz) as u64,
            next_image_ns: Arc::default(),
        };
        let shown = Shown {
            server: server.clone(),
            live: live.clone(),
            arm: cfg.arm.clone(),
            joint_names: cfg.arm.joints.iter().map(|j| j.name.clone()).collect(),
        };
        let thread = std::thread::Builder::new()
            .name("live".into())
            .spawn(move || shown.run(rx))?;
        Ok((
            Self {
                server,
                thread: Some(thread),
            },
            feed,
        ))
    }

    /// The address it listens on (the configured port, or the one picked for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.server.local_addr()
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The encoding thread's state.
struct Shown {
    server: Arc<Server>,
    live: LiveConfig,
    arm: ArmConfig,
    joint_names: Vec<String>,
}

impl Shown {
    fn run(self, rx: Receiver<LiveItem>) {
        while let Ok(item) = rx.recv() {
            self.show(item);
        }
    }

    fn publish(&self, ch: Ch, t_ns: u64, payload: impl FnOnce() -> Vec<u8>) {
        if self.server.wanted(ch.id()) {
            self.server.publish(ch.id(), t_ns, payload());
        }
    }

    /// [`publish`](Self::publish) for an encoding that may fail (a frame
    /// that does not decode): the failure is logged, nothing is sent.
    fn try_publish(&self, ch: Ch, t_ns: u64, payload: impl FnOnce() -> Result<Vec<u8>, String>) {
        if self.server.wanted(ch.id()) {
            match payload() {
                Ok(p) => self.server.publish(ch.id(), t_ns, p),
                Err(e) => tracing::debug!(channel = ?ch, error = %e, "live image not encoded"),
            }
        }
    }

    fn show(&self, item: LiveItem) {
        let live = &self.live;
        match item {
            LiveItem::Pair {
                frames,
                masks,
                t_ns,
            } => {
                for cam in 0..2 {
                    let image = [Ch::Image0, Ch::Image1][cam];
                    let sil = [Ch::Silhouette0, Ch::Silhouette1][cam];
                    let (scale, quality) = (live.image_scale, live.jpeg_quality);
                    self.try_publish(image, frames[cam].t_ns, || {
                        scene::camera_image(cam, &frames[cam], scale, quality)
                    });
                    self.try_publish(sil, t_ns, || {
                        scene::silhouette(cam, t_ns, &masks[cam], scale)
                    });
                }
            }
            LiveItem::Event(Event::Joints(r)) => {
                // Another arity is the driver's to refuse; nothing to draw.
                if r.joints_deg.len() == self.joint_names.len() {
                    self.publish(Ch::Joints, r.t_ns, || {
                        JointStates::from_degrees(r.t_ns, &self.joint_names, &r.joints_deg)
                            .encode_to_vec()
                    });
                    self.publish(Ch::Arm, r.t_ns, || {
                        scene::controller_arm(&self.arm, r.t_ns, &r.joints_deg)
                    });
                }
            }
            LiveItem::Event(e) => {
                if let Event::Estimate(e) = &e
                    && e.mean.len() == self.arm.learned.len()
                {
                    self.publish(Ch::ArmEstimate, e.t_ns(), || {
                        scene::estimated_arm(&self.arm, e.t_ns(), &e.mean)
                    });
                }
                let ch = match &e {
                    Event::Estimate(_) => Ch::Estimate,
                    Event::Plan { .. } => Ch::Plan,
                    Event::Goal { .. } => Ch::Goal,
                    Event::Status(_) => Ch::Status,
                    Event::Joints(_) => return,
                };
                if self.server.wanted(ch.id())
                    && let Some((_, t_ns, doc)) = e.document()
                {
                    self.server
                        .publish(ch.id(), t_ns, doc.to_string().into_bytes());
                }
            }
        }
    }
}
