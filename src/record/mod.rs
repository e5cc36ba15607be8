//! Recordings: MCAP files that Foxglove opens as they are, and that play
//! back as [`FrameSource`](visroad_camera::FrameSource)s with the original
//! timestamps and sequence numbers, so the same pairing code runs on them.
//!
//! Layout of a recording (lz4-compressed chunks by default):
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/cam0/image`, `/cam1/image` | `foxglove.RawImage` (`mono8`, `rgb8`, `yuyv`) or `foxglove.CompressedImage` (`jpeg`) | the frames, protobuf |
//! | `/cam0/frame_meta`, `/cam1/frame_meta` | `visroad.FrameMeta` (JSON) | `{seq, t_mono_ns}` of each frame, written just before it |
//! | `/joints` | `foxglove.JointStates` | joint angles in radians (Foxglove's convention), when known |
//! | `/cam0/calibration`, `/cam1/calibration`, `/tf` | `foxglove.CameraCalibration`, `foxglove.FrameTransforms` | the cameras' intrinsics and poses from the configuration, once (live recordings) |
//! | `/estimate`, `/serial`, `/goal`, `/plan`, `/status` | JSON Schemas (`json_topics`) | `daemon --record` only |
//!
//! Every message's log and publish time is its capture time on the wall
//! clock (so Foxglove's timeline shows when it happened): the capture time
//! on `CLOCK_MONOTONIC` plus the offset between the clocks when the
//! recording began, which the metadata record keeps
//! (`log_time_offset_ns`, wall minus monotonic) so that playback gives
//! back the monotonic stamps (files without it were written on the
//! monotonic clock). A metadata record `visroad` holds the program
//! version, the whole configuration (TOML), the source and the cameras'
//! formats. MJPEG frames are stored with their Huffman tables repaired.

pub mod cameras;
pub mod collect;
mod error;
pub mod export;
pub mod foxglove;
pub mod import;
mod joints;
pub mod json_topics;
mod lengths;
mod playback;
mod reader;
mod writer;

pub use error::{ConvertError, RecordError};
pub use joints::{JointSample, JointTimeline, Label};
pub use playback::{Pace, Playback};
pub use reader::{Entry, RecordingReader};
pub use writer::{RecordCounts, RecordingInfo, RecordingWriter};

/// Image topic of camera `cam`.
pub const IMAGE_TOPICS: [&str; 2] = ["/cam0/image", "/cam1/image"];
/// Frame metadata topic of camera `cam`.
pub const META_TOPICS: [&str; 2] = ["/cam0/frame_meta", "/cam1/frame_meta"];
pub const JOINTS_TOPIC: &str = "/joints";
/// The topic of the cameras' poses (`foxglove.FrameTransforms`).
pub const TF_TOPIC: &str = "/tf";
/// Name of the metadata record with version and configuration.
pub const METADATA_NAME: &str = "visroad";
/// The metadata key of the wall-minus-monotonic offset of log times.
pub const LOG_OFFSET_KEY: &str = "log_time_offset_ns";
/// Schema name of the frame metadata channels.
pub const FRAME_META_SCHEMA: &str = "visroad.FrameMeta";

/// `/camN/frame_meta`: what `foxglove.RawImage` has no field for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FrameMeta {
    pub seq: u64,
    pub t_mono_ns: u64,
}

/// JSON schema of [`FrameMeta`].
pub const FRAME_META_JSON_SCHEMA: &str = r#"{"type":"object","title":"visroad.FrameMeta","properties":{"seq":{"type":"integer","description":"frame sequence number as the source counts (gaps are drops)"},"t_mono_ns":{"type":"integer","description":"capture time, CLOCK_MONOTONIC nanoseconds"}},"required":["seq","t_mono_ns"]}"#;

#[cfg(test)]
mod tests;
