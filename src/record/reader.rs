//! Reading a recording front to back with the mcap crate's sans-io reader,
//! counting the bytes fed to it, so that a truncated or corrupt file gives
//! an error with the offset where reading stopped, after every message
//! before it has been delivered.

use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use prost::Message as _;
use visroad_camera::{Frame, PixelFormat};
use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;

use super::foxglove::{self, CompressedImage, JointStates, RawImage};
use super::{
    FrameMeta, IMAGE_TOPICS, JOINTS_TOPIC, JointSample, LOG_OFFSET_KEY, META_TOPICS, METADATA_NAME,
    RecordError, RecordingInfo,
};

/// Non-chunk records larger than this are taken as corruption.
const RECORD_LENGTH_LIMIT: usize = 256 << 20;

/// One thing a recording holds, in file order.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    Frame { cam: usize, frame: Frame },
    Joints(JointSample),
}

#[derive(Debug, Clone, Copy)]
enum Channel {
    RawImage(usize),
    CompressedImage(usize),
    Meta(usize),
    Joints,
    Other,
}

/// Per-file state the records build up.
#[derive(Default)]
struct State {
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, Channel>,
    pending_meta: [Option<FrameMeta>; 2],
    info: Option<RecordingInfo>,
    messages: u64,
    /// Wall minus monotonic of the log times (0: monotonic log times).
    log_offset_ns: i64,
}

/// A recording opened for reading.
pub struct RecordingReader {
    path: PathBuf,
    file: File,
    len: u64,
    fed: u64,
    lin: LinearReader,
    state: State,
    stash: VecDeque<Entry>,
    done: bool,
}

impl RecordingReader {
    /// Opens `path` and reads up to its metadata record.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let io = |error| RecordError::Io {
            path: path.to_path_buf(),
            error,
        };
        let file = crate::input_file::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        // A chunk's CRC is checked before any of its records is handed out:
        // checked only at the chunk's end, lz4 turns damage into garbage
        // messages that fail to decode before the CRC names it as damage.
        // The data and summary CRCs catch damage to the records outside chunks
        // (message indexes, the summary), which reading would otherwise skip.
        let options = LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT);
        let mut reader = Self {
            path: path.to_path_buf(),
            file,
            len,
            fed: 0,
            lin: LinearReader::new_with_options(options),
            state: State::default(),
            stash: VecDeque::new(),
            done: false,
        };
        // Our writer puts the metadata first; other files may not have one.
        while reader.state.info.is_none() && reader.stash.is_empty() {
            match reader.read_entry()? {
                Some(e) => reader.stash.push_back(e),
                None => break,
            }
        }
        Ok(reader)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The `visroad` metadata record, if the file has one before its first message.
    pub fn info(&self) -> Option<&RecordingInfo> {
        self.state.info.as_ref()
    }

    /// Messages read so far.
    pub fn messages(&self) -> u64 {
        self.state.messages
    }

    /// Bytes of the file read so far, and its length.
    pub fn progress(&self) -> (u64, u64) {
        (self.fed, self.len)
    }

    /// The next frame or joint reading; `None` at the end of an intact file.
    pub fn next_entry(&mut self) -> Result<Option<Entry>, RecordError> {
        match self.stash.pop_front() {
            Some(e) => Ok(Some(e)),
            None => self.read_entry(),
        }
    }

    fn read_entry(&mut self) -> Result<Option<Entry>, RecordError> {
        while !self.done {
            let Some(event) = self.lin.next_event() else {
                self.done = true;
                break;
            };
            match event {
                Err(e) => {
                    self.done = true;
                    return Err(self.damaged(e));
                }
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let buf = self.lin.insert(need);
                    let n = loop {
                        match self.file.read(buf) {
                            Ok(n) => break n,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                            Err(error) => {
                                self.done = true;
                                return Err(RecordError::Io {
                                    path: self.path.clone(),
                                    error,
                                });
                            }
                        }
                    };
                    self.fed += n as u64;
                    self.lin.notify_read(n);
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    let parsed = super::lengths::check(opcode, data)
                        .map_err(Corrupt::Lengths)
                        .and_then(|()| mcap::parse_record(opcode, data).map_err(Corrupt::Mcap));
                    let record = match parsed {
                        Ok(r) => r,
                        Err(e) => {
                            self.done = true;
                            return Err(damaged(
                                &self.path,
                                e,
                                self.fed,
                                self.len,
                                self.state.messages,
                            ));
                        }
                    };
                    match self.state.handle(record) {
                        Ok(Some(entry)) => return Ok(Some(entry)),
                        Ok(None) => {}
                        Err(message) => {
                            self.done = true;
                            return Err(RecordError::Content {
                                path: self.path.clone(),
                                message: format!("near byte {}: {message}", self.fed),
                            });
                        }
                    }
                }
            }
        }
        Ok(None)
    }

    fn damaged(&self, e: mcap::McapError) -> RecordError {
        damaged(
            &self.path,
            Corrupt::Mcap(e),
            self.fed,
            self.len,
            self.state.messages,
        )
    }
}

/// Why a record could not be read: the mcap crate's reason, or a length
/// prefix that [`super::lengths`] found running past its record.
enum Corrupt {
    Mcap(mcap::McapError),
    Lengths(String),
}

fn damaged(path: &Path, e: Corrupt, offset: u64, len: u64, messages: u64) -> RecordError {
    let (what, message) = match e {
        Corrupt::Mcap(mcap::McapError::UnexpectedEof) => (
            "file ends early (truncated: was the recording interrupted?)",
            mcap::McapError::UnexpectedEof.to_string(),
        ),
        Corrupt::Mcap(e) => ("corrupt data", e.to_string()),
        Corrupt::Lengths(message) => ("corrupt data", message),
    };
    RecordError::Damaged {
        path: path.to_path_buf(),
        what,
        offset,
        len,
        messages,
        message,
    }
}

impl State {
    fn handle(&mut self, record: Record<'_>) -> Result<Option<Entry>, String> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let schema = self.schemas.get(&c.schema_id).map(String::as_str);
                let cam = |topics: [&str; 2]| topics.iter().position(|t| *t == c.topic);
                let kind = match (cam(IMAGE_TOPICS), cam(META_TOPICS), schema) {
                    (Some(i), _, Some(s)) if s == foxglove::RAW_IMAGE.name => Channel::RawImage(i),
                    (Some(i), _, Some(s)) if s == foxglove::COMPRESSED_IMAGE.name => {
                        Channel::CompressedImage(i)
                    }
                    (Some(_), _, s) => {
                        return Err(format!("{} has unsupported schema {s:?}", c.topic));
                    }
                    (_, Some(i), _) => Channel::Meta(i),
                    _ if c.topic == JOINTS_TOPIC && schema == Some(foxglove::JOINT_STATES.name) => {
                        Channel::Joints
                    }
                    _ => Channel::Other,
                };
                self.channels.insert(c.id, kind);
            }
            Record::Message { header, data } => {
                self.messages += 1;
                let Some(&kind) = self.channels.get(&header.channel_id) else {
                    return Err(format!(
                        "message on channel {} before its channel record",
                        header.channel_id
                    ));
                };
                return self.message(kind, &header, &data);
            }
            Record::Metadata(m) if m.name == METADATA_NAME => {
                self.info = Some(RecordingInfo::from_map(&m.metadata)?);
                if let Some(v) = m.metadata.get(LOG_OFFSET_KEY) {
                    self.log_offset_ns = v.parse().map_err(|_| {
                        format!("metadata `{METADATA_NAME}`: `{LOG_OFFSET_KEY}` is not an integer")
                    })?;
                }
            }
            _ => {}
        }
        Ok(None)
    }

    fn message(
        &mut self,
        kind: Channel,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> Result<Option<Entry>, String> {
        // Back on the monotonic clock the frames were captured on.
        let t_ns = header.log_time.saturating_add_signed(-self.log_offset_ns);
        let mut frame = |cam: usize, format, width, height, data| {
            let seq = match self.pending_meta[cam].take() {
                Some(m) if m.t_mono_ns == t_ns => m.seq,
                _ => u64::from(header.sequence),
            };
            let frame = Frame {
                seq,
                t_ns,
                format,
                width,
                height,
                data,
            };
            frame
                .validate()
                .map_err(|e| format!("{} frame {seq}: {e}", IMAGE_TOPICS[cam]))?;
            Ok(Some(Entry::Frame { cam, frame }))
        };
        match kind {
            Channel::RawImage(cam) => {
                let img =
                    RawImage::decode(data).map_err(|e| format!("{}: {e}", IMAGE_TOPICS[cam]))?;
                let format = match img.encoding.as_str() {
                    "mono8" => PixelFormat::Gray8,
                    "rgb8" => PixelFormat::Rgb8,
                    "yuyv" | "yuv422_yuy2" => PixelFormat::Yuyv,
                    other => {
                        return Err(format!(
                            "{}: unsupported encoding `{other}`",
                            IMAGE_TOPICS[cam]
                        ));
                    }
                };
                let row = format.frame_len(img.width, 1).unwrap_or(0);
                let step = img.step as usize;
                let pixels = if step == row || img.height == 0 {
                    img.data
                } else if step > row && img.data.len() >= step * img.height as usize {
                    img.data
                        .chunks(step)
                        .take(img.height as usize)
                        .flat_map(|r| &r[..row])
                        .copied()
                        .collect()
                } else {
                    return Err(format!(
                        "{}: step {step} does not fit width {} ({row} bytes per row)",
                        IMAGE_TOPICS[cam], img.width
                    ));
                };
                frame(cam, format, img.width, img.height, pixels)
            }
            Channel::CompressedImage(cam) => {
                let img = CompressedImage::decode(data)
                    .map_err(|e| format!("{}: {e}", IMAGE_TOPICS[cam]))?;
                if img.format != "jpeg" {
                    return Err(format!(
                        "{}: unsupported compressed format `{}` (expected jpeg)",
                        IMAGE_TOPICS[cam], img.format
                    ));
                }
                let (w, h) = jpeg_dimensions(&img.data)
                    .map_err(|e| format!("{}: JPEG frame header: {e}", IMAGE_TOPICS[cam]))?;
                frame(cam, PixelFormat::Mjpeg, w, h, img.data)
            }
            Channel::Meta(cam) => {
                let meta: FrameMeta = serde_json::from_slice(data)
                    .map_err(|e| format!("{}: {e}", META_TOPICS[cam]))?;
                self.pending_meta[cam] = Some(meta);
                Ok(None)
            }
            Channel::Joints => {
                let msg = JointStates::decode(data).map_err(|e| format!("{JOINTS_TOPIC}: {e}"))?;
                let mut names = Vec::with_capacity(msg.joints.len());
                let mut deg = Vec::with_capacity(msg.joints.len());
                for j in msg.joints {
                    let p = j.position.filter(|p| p.is_finite()).ok_or_else(|| {
                        format!("{JOINTS_TOPIC}: joint `{}` has no position", j.name)
                    })?;
                    deg.push(p.to_degrees());
                    names.push(j.name);
                }
                Ok(Some(Entry::Joints(JointSample { t_ns, names, deg })))
            }
            Channel::Other => Ok(None),
        }
    }
}

/// Width and height from a JPEG's frame header.
fn jpeg_dimensions(jpeg: &[u8]) -> Result<(u32, u32), String> {
    let mut decoder = JpegDecoder::new(ZCursor::new(jpeg));
    decoder.decode_headers().map_err(|e| e.to_string())?;
    let (w, h) = decoder.dimensions().ok_or("no frame header")?;
    Ok((w as u32, h as u32))
}
