//! `visroad daemon --record REC.mcap`: the live session to MCAP on a thread
//! of its own, so writing never holds up estimation or the serial line.
//! Both cameras' frames (`/cam0/image`, `/cam1/image`, as `visroad record`
//! writes them), every estimate (`/estimate`, JSON) and the serial traffic
//! byte for byte in both directions (`/serial`, JSON: the [`Recorder`] is
//! the sink of a [`visroad_crs::Tap`] on the driver's transport) and the
//! controller's position readings (`/joints`, `foxglove.JointStates`), each
//! plan sent (`/plan`), every goal response (`/goal`) and the daemon's
//! status (`/status`), after the cameras' calibration and poses
//! (`/camN/calibration`, `/tf`). The JSON topics carry JSON Schemas
//! ([`crate::record::json_topics`]); their documents are [`super::session`]'s. A full
//! queue drops what it cannot hold and counts it; the file is finished when
//! every sender has gone.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::Duration;

use serde_json::json;
use visroad_camera::Frame;
use visroad_camera::clock::monotonic_ns;
use visroad_crs::Direction;

use super::session::Event;
use crate::config::Config;
use crate::record::json_topics::SERIAL;
use crate::record::{RecordCounts, RecordError, RecordingInfo, RecordingWriter};

/// Items the recorder holds for the writer (about two seconds of frames).
const QUEUE: usize = 256;

/// One thing to record.
#[derive(Debug)]
pub enum RecordItem {
    Frame {
        cam: usize,
        frame: Frame,
    },
    Serial {
        t_ns: u64,
        sent: bool,
        bytes: Vec<u8>,
    },
    /// Estimates, readings, plans, goal responses, status.
    Event(Event),
}

/// The sending side, cheap to clone into every thread that records.
#[derive(Debug, Clone)]
pub struct Recorder {
    tx: SyncSender<RecordItem>,
    dropped: Arc<AtomicU64>,
}

impl Recorder {
    /// Queues `item`; drops it (and counts it) when the writer is behind.
    pub fn record(&self, item: RecordItem) {
        if let Err(TrySendError::Full(_)) = self.tx.try_send(item) {
            let n = self.dropped.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                tracing::warn!(dropped = n, "recording falls behind; items dropped");
            }
        }
    }
}

/// A recording being made: the file and the queue that feeds it.
pub struct Recording {
    writer: RecordingWriter,
    rx: Receiver<RecordItem>,
    recorder: Recorder,
    /// Names of every axis, for `/joints`.
    joint_names: Vec<String>,
}

impl Recording {
    /// Creates the file (refusing an existing one unless `overwrite`).
    pub fn create(
        path: &Path,
        cfg: &Config,
        config_text: &str,
        source: &str,
        fps: f64,
        overwrite: bool,
    ) -> Result<Self, RecordError> {
        let info = RecordingInfo::new(
            config_text,
            source,
            fps,
            [cfg.cameras[0].device.clone(), cfg.cameras[1].device.clone()],
        );
        let mut writer = RecordingWriter::create(path, &cfg.record, &info, overwrite)?;
        writer.write_cameras(monotonic_ns(), &cfg.cameras)?;
        let (tx, rx) = sync_channel(QUEUE);
        Ok(Self {
            writer,
            rx,
            recorder: Recorder {
                tx,
                dropped: Arc::default(),
            },
            joint_names: cfg.arm.joints.iter().map(|j| j.name.clone()).collect(),
        })
    }

    /// A sender for a thread that records.
    pub fn recorder(&self) -> Recorder {
        self.recorder.clone()
    }

    /// Writes everything queued until every other [`Recorder`] is dropped,
    /// then finishes the file.
    pub fn run(self) -> Result<RecordCounts, RecordError> {
        let Self {
            writer,
            rx,
            recorder,
            joint_names,
        } = self;
        drop(recorder);
        write_all(writer, rx, &joint_names)
    }
}

fn write_all(
    mut writer: RecordingWriter,
    rx: Receiver<RecordItem>,
    joint_names: &[String],
) -> Result<RecordCounts, RecordError> {
    loop {
        let item = match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(item) => item,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
        };
        match item {
            RecordItem::Frame { cam, frame } => writer.write_frame(cam, &frame)?,
            RecordItem::Serial { t_ns, sent, bytes } => writer.write_json(
                &SERIAL,
                t_ns,
                &json!({
                    "dir": if sent { "tx" } else { "rx" },
                    "text": String::from_utf8_lossy(&bytes),
                }),
            )?,
            // A reading of another arity (a misconfigured controller) is
            // the driver's to refuse; the recording keeps going without it.
            RecordItem::Event(Event::Joints(r)) => {
                if r.joints_deg.len() == joint_names.len() {
                    writer.write_joints(r.t_ns, joint_names, &r.joints_deg)?
                }
            }
            RecordItem::Event(e) => {
                if let Some((topic, t_ns, doc)) = e.document() {
                    writer.write_json(topic, t_ns, &doc)?
                }
            }
        }
    }
    writer.finish()
}

impl visroad_crs::TapSink for Recorder {
    fn bytes(&self, dir: Direction, bytes: &[u8]) {
        self.record(RecordItem::Serial {
            t_ns: monotonic_ns(),
            sent: dir == Direction::Sent,
            bytes: bytes.to_vec(),
        });
    }
}
