//! A recording played back as one camera's [`FrameSource`]: frames keep
//! their recorded timestamps and sequence numbers, and come either as fast
//! as they can be read or at the recorded pace. Two playbacks of the same
//! file share a [`Pace`], so both cameras keep their recorded timing
//! relative to each other.

use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use visroad_camera::{Frame, FrameError, FrameSource};

use super::{Entry, RecordError, RecordingReader};

/// Replays recorded time: the first frame any playback sharing this pace
/// delivers anchors recorded time to the wall clock.
#[derive(Debug, Clone)]
pub struct Pace {
    speed: f64,
    anchor: Arc<OnceLock<(Instant, u64)>>,
}

impl Pace {
    /// `speed` 1.0 is real time, 2.0 twice as fast.
    pub fn new(speed: f64) -> Self {
        Self {
            speed,
            anchor: Arc::new(OnceLock::new()),
        }
    }

    fn wait_for(&self, t_ns: u64) {
        let &(start, t0) = self.anchor.get_or_init(|| (Instant::now(), t_ns));
        let due = Duration::from_secs_f64(t_ns.saturating_sub(t0) as f64 / 1e9 / self.speed);
        if let Some(left) = (start + due).checked_duration_since(Instant::now()) {
            std::thread::sleep(left);
        }
    }
}

/// Camera `cam` of a recording.
pub struct Playback {
    name: String,
    cam: usize,
    reader: RecordingReader,
    pace: Option<Pace>,
    salvage: bool,
    damage: Option<RecordError>,
}

impl Playback {
    /// Plays camera `cam` of `path`, paced when `pace` is given. With
    /// `salvage`, a truncated or corrupt file ends the stream (with a
    /// warning) where the damage starts instead of failing it.
    pub fn open(
        path: &Path,
        cam: usize,
        pace: Option<Pace>,
        salvage: bool,
    ) -> Result<Self, RecordError> {
        Ok(Self {
            name: format!("{} cam{cam}", path.display()),
            cam,
            reader: RecordingReader::open(path)?,
            pace,
            salvage,
            damage: None,
        })
    }

    pub fn reader(&self) -> &RecordingReader {
        &self.reader
    }

    /// The damage that ended a salvaged stream early, if any.
    pub fn damage(&self) -> Option<&RecordError> {
        self.damage.as_ref()
    }
}

impl FrameSource for Playback {
    fn name(&self) -> &str {
        &self.name
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
        if self.damage.is_some() {
            return Ok(None);
        }
        loop {
            match self.reader.next_entry() {
                Ok(Some(Entry::Frame { cam, frame })) if cam == self.cam => {
                    if let Some(p) = &self.pace {
                        p.wait_for(frame.t_ns);
                    }
                    return Ok(Some(frame));
                }
                Ok(Some(_)) => {}
                Ok(None) => return Ok(None),
                Err(e) if self.salvage && e.is_damage() => {
                    tracing::warn!("{e}; playing what was readable");
                    self.damage = Some(e);
                    return Ok(None);
                }
                Err(e) => {
                    return Err(FrameError::Source {
                        source_name: self.name.clone(),
                        message: e.to_string(),
                    });
                }
            }
        }
    }
}
