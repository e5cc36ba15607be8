//! Writing a recording. Frames and joint readings go into lz4 chunks as
//! they come; a chunk is written whenever it fills, so a process that dies
//! leaves a file whose complete chunks are still readable.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use prost::Message as _;
use visroad_camera::{Frame, PixelFormat};

use super::cameras::camera_messages;
use super::foxglove::{self, CompressedImage, JointStates, RawImage, Timestamp};
use super::json_topics::JsonTopic;
use super::{
    FRAME_META_JSON_SCHEMA, FRAME_META_SCHEMA, FrameMeta, IMAGE_TOPICS, JOINTS_TOPIC,
    LOG_OFFSET_KEY, META_TOPICS, METADATA_NAME, RecordError, TF_TOPIC,
};
use crate::config::{CameraConfig, RecordCompression, RecordConfig, RecordImages};
use crate::imageio::ImageFile as _;

/// What the metadata record says about a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    /// visroad's version.
    pub version: String,
    /// The configuration in force, as TOML text.
    pub config_toml: String,
    /// Where the frames came from (`v4l2`, `sim`, `import DIR`).
    pub source: String,
    /// Nominal frame rate of the sources.
    pub fps: f64,
    /// Per camera: device and negotiated format, or what stands in for them.
    pub cameras: [String; 2],
}

impl RecordingInfo {
    /// Info stamped with this build's version.
    pub fn new(config_toml: &str, source: &str, fps: f64, cameras: [String; 2]) -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION").to_string(),
            config_toml: config_toml.to_string(),
            source: source.to_string(),
            fps,
            cameras,
        }
    }

    pub(super) fn to_map(&self) -> BTreeMap<String, String> {
        BTreeMap::from([
            ("version".into(), self.version.clone()),
            ("config".into(), self.config_toml.clone()),
            ("source".into(), self.source.clone()),
            ("fps".into(), self.fps.to_string()),
            ("cam0".into(), self.cameras[0].clone()),
            ("cam1".into(), self.cameras[1].clone()),
        ])
    }

    pub(super) fn from_map(m: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |k: &str| {
            m.get(k)
                .cloned()
                .ok_or_else(|| format!("metadata `{METADATA_NAME}` has no `{k}`"))
        };
        let fps: f64 = get("fps")?
            .parse()
            .ok()
            .filter(|f: &f64| *f > 0.0 && f.is_finite())
            .ok_or_else(|| format!("metadata `{METADATA_NAME}`: `fps` is not a positive number"))?;
        Ok(Self {
            version: get("version")?,
            config_toml: get("config")?,
            source: get("source")?,
            fps,
            cameras: [get("cam0")?, get("cam1")?],
        })
    }
}

/// Messages written, per kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecordCounts {
    pub frames: [u64; 2],
    pub joints: u64,
    /// Messages on JSON topics ([`RecordingWriter::write_json`]).
    pub json: u64,
}

struct ImageChannel {
    id: u16,
    format: PixelFormat,
    width: u32,
    height: u32,
}

/// An MCAP recording being written.
pub struct RecordingWriter {
    path: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    images: [Option<ImageChannel>; 2],
    metas: [u16; 2],
    joints: Option<(u16, Vec<String>)>,
    /// JSON channels by topic, created by their first message.
    json: BTreeMap<String, (u16, u64)>,
    counts: RecordCounts,
    /// Wall clock minus `CLOCK_MONOTONIC` when the recording began.
    log_offset_ns: i64,
    /// JPEG quality for uncompressed frames (`record.images = "jpeg"`).
    jpeg_quality: Option<u8>,
}

impl RecordingWriter {
    /// Creates `path` (refusing an existing file unless `overwrite`) and
    /// writes the metadata record.
    pub fn create(
        path: &Path,
        cfg: &RecordConfig,
        info: &RecordingInfo,
        overwrite: bool,
    ) -> Result<Self, RecordError> {
        if path.exists() && !overwrite {
            return Err(RecordError::Usage {
                path: path.to_path_buf(),
                message: "already exists; choose another --out or pass --force".into(),
            });
        }
        let io = |error| RecordError::Io {
            path: path.to_path_buf(),
            error,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = File::create(path).map_err(io)?;
        let options = mcap::WriteOptions::new()
            .compression(match cfg.compression {
                RecordCompression::Lz4 => Some(mcap::Compression::Lz4),
                RecordCompression::None => None,
            })
            .chunk_size(Some(cfg.chunk_size_kib * 1024))
            .profile("")
            .library(format!("visroad {}", env!("CARGO_PKG_VERSION")));
        let mcap_err = |error| RecordError::Write {
            path: path.to_path_buf(),
            error,
        };
        let mut mcap = options
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(mcap_err)?;
        let log_offset_ns = visroad_camera::clock::wall_minus_monotonic_ns();
        let mut metadata = info.to_map();
        metadata.insert(LOG_OFFSET_KEY.into(), log_offset_ns.to_string());
        mcap.write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.into(),
            metadata,
        })
        .map_err(mcap_err)?;
        let meta_schema = mcap
            .add_schema(
                FRAME_META_SCHEMA,
                "jsonschema",
                FRAME_META_JSON_SCHEMA.as_bytes(),
            )
            .map_err(mcap_err)?;
        let mut metas = [0; 2];
        for (cam, topic) in META_TOPICS.iter().enumerate() {
            metas[cam] = mcap
                .add_channel(meta_schema, topic, "json", &BTreeMap::new())
                .map_err(mcap_err)?;
        }
        Ok(Self {
            path: path.to_path_buf(),
            mcap,
            images: [None, None],
            metas,
            joints: None,
            json: BTreeMap::new(),
            counts: RecordCounts::default(),
            log_offset_ns,
            jpeg_quality: (cfg.images == RecordImages::Jpeg).then_some(cfg.jpeg_quality),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn counts(&self) -> RecordCounts {
        self.counts
    }

    fn mcap_err(&self, error: mcap::McapError) -> RecordError {
        RecordError::Write {
            path: self.path.clone(),
            error,
        }
    }

    fn write(&mut self, channel: u16, seq: u64, t_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        let wall_ns = t_ns.saturating_add_signed(self.log_offset_ns);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            // MCAP's field is 32 bits; the full number is in frame_meta.
            sequence: seq as u32,
            log_time: wall_ns,
            publish_time: wall_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|e| self.mcap_err(e))
    }

    /// The image channel of `cam`, created by its first frame; every later
    /// frame must have the same format and size.
    fn image_channel(&mut self, cam: usize, frame: &Frame) -> Result<u16, RecordError> {
        if let Some(ch) = &self.images[cam] {
            if (ch.format, ch.width, ch.height) != (frame.format, frame.width, frame.height) {
                return Err(RecordError::Usage {
                    path: self.path.clone(),
                    message: format!(
                        "camera {cam} changed from {:?} {}x{} to {:?} {}x{} within one recording",
                        ch.format, ch.width, ch.height, frame.format, frame.width, frame.height
                    ),
                });
            }
            return Ok(ch.id);
        }
        let schema = match (frame.format, self.jpeg_quality) {
            (PixelFormat::Mjpeg, _) | (_, Some(_)) => foxglove::COMPRESSED_IMAGE,
            _ => foxglove::RAW_IMAGE,
        };
        let id = self.proto_channel(IMAGE_TOPICS[cam], &schema)?;
        self.images[cam] = Some(ImageChannel {
            id,
            format: frame.format,
            width: frame.width,
            height: frame.height,
        });
        Ok(id)
    }

    /// Writes frame `frame` of camera `cam` (0 or 1) with its metadata.
    pub fn write_frame(&mut self, cam: usize, frame: &Frame) -> Result<(), RecordError> {
        frame.validate().map_err(|e| RecordError::Usage {
            path: self.path.clone(),
            message: format!("camera {cam} frame {}: {e}", frame.seq),
        })?;
        let channel = self.image_channel(cam, frame)?;
        let meta = serde_json::to_vec(&FrameMeta {
            seq: frame.seq,
            t_mono_ns: frame.t_ns,
        })
        .expect("plain struct serialises");
        self.write(self.metas[cam], frame.seq, frame.t_ns, &meta)?;
        let timestamp = Some(Timestamp::from_ns(frame.t_ns));
        let frame_id = format!("cam{cam}");
        let usage = |message: String| RecordError::Usage {
            path: self.path.clone(),
            message: format!("camera {cam} frame {}: {message}", frame.seq),
        };
        let bytes = match (frame.format, self.jpeg_quality) {
            (PixelFormat::Mjpeg, _) => CompressedImage {
                timestamp,
                frame_id,
                data: crate::vision::with_huffman_tables(&frame.data)
                    .map_err(|e| usage(e.to_string()))?
                    .into_owned(),
                format: "jpeg".into(),
            }
            .encode_to_vec(),
            (_, Some(quality)) => {
                let pic = crate::vision::to_picture(frame).map_err(|e| usage(e.to_string()))?;
                let (size, rgb, pixels) = pic.layout();
                let data =
                    crate::imageio::encode_jpeg(size, rgb, pixels, quality).map_err(usage)?;
                CompressedImage {
                    timestamp,
                    frame_id,
                    data,
                    format: "jpeg".into(),
                }
                .encode_to_vec()
            }
            (format, None) => RawImage {
                timestamp,
                frame_id,
                width: frame.width,
                height: frame.height,
                encoding: raw_encoding(format).into(),
                step: format.frame_len(frame.width, 1).unwrap_or(0) as u32,
                data: frame.data.clone(),
            }
            .encode_to_vec(),
        };
        self.write(channel, frame.seq, frame.t_ns, &bytes)?;
        self.counts.frames[cam] += 1;
        Ok(())
    }

    /// Writes each camera's intrinsics (`/camN/calibration`, frame `camN`)
    /// and pose in the world (`/tf`, `world` to `camN` in the optical
    /// convention: x right, y down, z forward) from the configuration, so
    /// Foxglove's 3D panel places the cameras and their images.
    pub fn write_cameras(
        &mut self,
        t_ns: u64,
        cameras: &[CameraConfig],
    ) -> Result<(), RecordError> {
        let (calibrations, poses) = camera_messages(t_ns, cameras);
        for (cam, calibration) in calibrations.iter().enumerate() {
            let topic = format!("/cam{cam}/calibration");
            let channel = self.proto_channel(&topic, &foxglove::CAMERA_CALIBRATION)?;
            self.write(channel, 0, t_ns, &calibration.encode_to_vec())?;
        }
        let channel = self.proto_channel(TF_TOPIC, &foxglove::FRAME_TRANSFORMS)?;
        self.write(channel, 0, t_ns, &poses.encode_to_vec())
    }

    /// A new protobuf channel on `topic` with `schema`.
    fn proto_channel(
        &mut self,
        topic: &str,
        schema: &foxglove::Schema,
    ) -> Result<u16, RecordError> {
        let id = self
            .mcap
            .add_schema(schema.name, schema.encoding, schema.data)
            .map_err(|e| self.mcap_err(e))?;
        self.mcap
            .add_channel(id, topic, "protobuf", &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))
    }

    /// Writes joint angles (degrees) read at `t_ns`; names must stay the same
    /// throughout a recording.
    pub fn write_joints(
        &mut self,
        t_ns: u64,
        names: &[String],
        deg: &[f64],
    ) -> Result<(), RecordError> {
        if names.len() != deg.len() {
            return Err(RecordError::Usage {
                path: self.path.clone(),
                message: format!("{} joint names for {} angles", names.len(), deg.len()),
            });
        }
        let channel = match &self.joints {
            Some((id, known)) if known == names => *id,
            Some((_, known)) => {
                return Err(RecordError::Usage {
                    path: self.path.clone(),
                    message: format!("joint names changed from {known:?} to {names:?}"),
                });
            }
            None => {
                let id = self.proto_channel(JOINTS_TOPIC, &foxglove::JOINT_STATES)?;
                self.joints = Some((id, names.to_vec()));
                id
            }
        };
        let msg = JointStates::from_degrees(t_ns, names, deg);
        let seq = self.counts.joints;
        self.write(channel, seq, t_ns, &msg.encode_to_vec())?;
        self.counts.joints += 1;
        Ok(())
    }

    /// Writes `value` on JSON topic `topic`, whose channel carries its JSON
    /// Schema, stamped `t_ns`.
    pub fn write_json(
        &mut self,
        topic: &JsonTopic,
        t_ns: u64,
        value: &serde_json::Value,
    ) -> Result<(), RecordError> {
        let (channel, seq) = match self.json.get(topic.topic) {
            Some(&c) => c,
            None => {
                let schema = self
                    .mcap
                    .add_schema(topic.schema_name, "jsonschema", topic.schema.as_bytes())
                    .map_err(|e| self.mcap_err(e))?;
                let id = self
                    .mcap
                    .add_channel(schema, topic.topic, "json", &BTreeMap::new())
                    .map_err(|e| self.mcap_err(e))?;
                (id, 0)
            }
        };
        self.write(channel, seq, t_ns, value.to_string().as_bytes())?;
        self.json
            .insert(topic.topic.to_string(), (channel, seq + 1));
        self.counts.json += 1;
        Ok(())
    }

    /// Writes the summary and index; the file is complete after this.
    pub fn finish(mut self) -> Result<RecordCounts, RecordError> {
        self.mcap.finish().map_err(|e| self.mcap_err(e))?;
        let path = self.path.clone();
        let file = self.mcap.into_inner();
        file.into_inner()
            .map_err(|e| RecordError::Io {
                path: path.clone(),
                error: e.into_error(),
            })?
            .sync_all()
            .map_err(|error| RecordError::Io { path, error })?;
        Ok(self.counts)
    }
}

/// `foxglove.RawImage` encoding of an uncompressed format.
pub(super) fn raw_encoding(format: PixelFormat) -> &'static str {
    match format {
        PixelFormat::Gray8 => "mono8",
        PixelFormat::Rgb8 => "rgb8",
        PixelFormat::Yuyv => "yuyv",
        PixelFormat::Mjpeg => "jpeg",
    }
}
