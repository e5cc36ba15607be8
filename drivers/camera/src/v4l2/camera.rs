//! One V4L2 camera: opened by path, format negotiated and checked, frames
//! streamed from MMAP buffers with monotonic timestamps and sequence
//! numbers that keep growing across reopens.

use std::path::{Path, PathBuf};
use std::time::Duration;

use v4l::buffer::{Flags as BufFlags, Type};
use v4l::capability::Flags as CapFlags;
use v4l::io::traits::{CaptureStream, Stream as _};
use v4l::prelude::*;
use v4l::video::Capture;
use v4l::video::capture::Parameters;
use v4l::{Format, FourCC, Fraction};

use super::DeviceError;
use crate::frame::{Frame, FrameError, FrameSource, PixelFormat};

/// What to ask the camera for.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureSpec {
    pub width: u32,
    pub height: u32,
    /// `Yuyv` or `Mjpeg`.
    pub format: PixelFormat,
    pub fps: f64,
    /// MMAP buffers in the driver's queue.
    pub buffers: u32,
    /// A stream that delivers nothing for this long is reopened.
    pub timeout: Duration,
    /// Reopen attempts after a timeout before giving up.
    pub reopen_attempts: u32,
}

/// What the driver agreed to.
#[derive(Debug, Clone, PartialEq)]
pub struct Negotiated {
    pub format: PixelFormat,
    pub width: u32,
    pub height: u32,
    /// Bytes per row of an uncompressed format.
    pub stride: u32,
    /// Frame rate the driver reports, if it reports one.
    pub fps: Option<f64>,
}

impl std::fmt::Display for Negotiated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}x{}",
            fourcc_of(self.format),
            self.width,
            self.height
        )?;
        if let Some(fps) = self.fps {
            write!(f, " @ {fps:.2} fps")?;
        }
        Ok(())
    }
}

/// Counters of one camera's capture.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CaptureStats {
    pub frames: u64,
    /// Frames missing from the driver's sequence numbers.
    pub seq_gaps: u64,
    /// Buffers the driver flagged as corrupt, or that were short, skipped.
    pub error_frames: u64,
    pub timeouts: u64,
    pub reopens: u64,
    /// Streams restarted after an interrupted wait.
    pub restarts: u64,
}

fn fourcc_of(format: PixelFormat) -> &'static str {
    match format {
        PixelFormat::Yuyv => "YUYV",
        PixelFormat::Mjpeg => "MJPG",
        PixelFormat::Gray8 => "GREY",
        PixelFormat::Rgb8 => "RGB3",
    }
}

/// A streaming camera; stops its stream before it is dropped.
pub struct V4l2Camera {
    path: PathBuf,
    name: String,
    spec: CaptureSpec,
    negotiated: Negotiated,
    // Declared before `dev`: the stream must go before the device handle.
    stream: Option<MmapStream<'static>>,
    dev: Device,
    seq: SeqMapper,
    /// The frame read while opening, handed out first.
    pending: Option<Frame>,
    stats: CaptureStats,
}

impl V4l2Camera {
    /// Opens `path`, negotiates `spec`, starts streaming and checks the first
    /// frame, so a missing, busy or unsuitable camera fails here, naming it.
    pub fn open(path: &Path, spec: &CaptureSpec) -> Result<Self, FrameError> {
        let (dev, negotiated) = open_device(path, spec)?;
        let mut cam = Self {
            path: path.to_path_buf(),
            name: path.display().to_string(),
            spec: spec.clone(),
            negotiated,
            stream: None,
            dev,
            seq: SeqMapper::default(),
            pending: None,
            stats: CaptureStats::default(),
        };
        cam.start_stream()?;
        cam.pending = cam.capture()?;
        tracing::info!(camera = %cam.name, format = %cam.negotiated, "camera streaming");
        Ok(cam)
    }

    pub fn negotiated(&self) -> &Negotiated {
        &self.negotiated
    }

    pub fn stats(&self) -> &CaptureStats {
        &self.stats
    }

    fn start_stream(&mut self) -> Result<(), DeviceError> {
        let mut stream = MmapStream::with_buffers(&self.dev, Type::VideoCapture, self.spec.buffers)
            .map_err(|e| DeviceError::from_io(&self.path, "REQBUFS", e))?;
        stream.set_timeout(self.spec.timeout);
        self.stream = Some(stream);
        Ok(())
    }

    /// Stops the stream explicitly: its `Drop` panics if `STREAMOFF` fails.
    fn stop_stream(&mut self) {
        let Some(mut stream) = self.stream.take() else {
            return;
        };
        match stream.stop() {
            Ok(()) => drop(stream),
            Err(e) if e.raw_os_error() == Some(libc::ENODEV) => drop(stream),
            Err(e) => {
                // Dropping would panic; leaking the buffers is the lesser harm.
                tracing::error!(camera = %self.name, error = %e, "STREAMOFF failed; stream buffers leaked");
                std::mem::forget(stream);
            }
        }
    }

    /// After a timeout: the stream is dropped and the device reopened (the
    /// crate cannot resume a timed-out stream).
    fn reopen(&mut self) -> Result<(), FrameError> {
        let mut last = String::new();
        for attempt in 1..=self.spec.reopen_attempts {
            self.stop_stream();
            std::thread::sleep(Duration::from_millis(100 * u64::from(attempt)));
            let result = open_device(&self.path, &self.spec).and_then(|(dev, negotiated)| {
                if negotiated != self.negotiated {
                    return Err(DeviceError::Format {
                        path: self.path.clone(),
                        message: format!(
                            "after reopening, the driver chose {negotiated} instead of {}",
                            self.negotiated
                        ),
                    });
                }
                self.dev = dev;
                self.start_stream()
            });
            match result {
                Ok(()) => {
                    self.stats.reopens += 1;
                    self.seq.restarted = true;
                    tracing::warn!(camera = %self.name, attempt, "camera stalled; reopened");
                    return Ok(());
                }
                Err(e) => {
                    tracing::warn!(camera = %self.name, attempt, error = %e, "reopen failed");
                    last = e.to_string();
                }
            }
        }
        Err(DeviceError::Stalled {
            path: self.path.clone(),
            timeout_ms: self.spec.timeout.as_millis() as u64,
            attempts: self.spec.reopen_attempts,
            last: if last.is_empty() {
                "no reopen allowed (capture.reopen_attempts = 0)".into()
            } else {
                last
            },
        }
        .into())
    }

    /// The next good frame from the driver.
    fn capture(&mut self) -> Result<Option<Frame>, FrameError> {
        loop {
            let stream = self
                .stream
                .as_mut()
                .expect("stream is open while capturing");
            let (buf, meta) = match stream.next() {
                Ok((buf, meta)) => (buf, *meta),
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                    self.stats.timeouts += 1;
                    self.reopen()?;
                    continue;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                    // The crate would re-queue a buffer the kernel owns; restart instead.
                    self.stats.restarts += 1;
                    self.stop_stream();
                    self.start_stream()?;
                    self.seq.restarted = true;
                    continue;
                }
                Err(e) => return Err(DeviceError::from_io(&self.path, "DQBUF", e).into()),
            };
            if meta.flags.contains(BufFlags::ERROR) {
                self.stats.error_frames += 1;
                continue;
            }
            if meta.flags.bits() & BufFlags::TIMESTAMP_MASK.bits()
                != BufFlags::TIMESTAMP_MONOTONIC.bits()
            {
                return Err(DeviceError::Format {
                    path: self.path.clone(),
                    message: format!(
                        "buffer timestamps are not CLOCK_MONOTONIC (flags {:#x}); frames of two cameras could not be paired",
                        meta.flags.bits()
                    ),
                }
                .into());
            }
            let used = (meta.bytesused as usize).min(buf.len());
            let Some(data) = payload(&self.negotiated, &buf[..used]) else {
                self.stats.error_frames += 1;
                continue;
            };
            let t_ns =
                meta.timestamp.sec as u64 * 1_000_000_000 + meta.timestamp.usec as u64 * 1000;
            let period_ns = 1e9 / self.negotiated.fps.unwrap_or(self.spec.fps);
            let (seq, gap) = self.seq.map(u64::from(meta.sequence), t_ns, period_ns);
            self.stats.seq_gaps += gap;
            self.stats.frames += 1;
            return Ok(Some(Frame {
                seq,
                t_ns,
                format: self.negotiated.format,
                width: self.negotiated.width,
                height: self.negotiated.height,
                data,
            }));
        }
    }
}

/// Turns the driver's sequence numbers, which restart at 0 whenever the
/// stream restarts, into numbers that keep growing, so gaps stay countable.
#[derive(Debug, Clone, Default)]
struct SeqMapper {
    base: u64,
    /// Sequence number and time of the last frame handed out.
    last: Option<(u64, u64)>,
    /// Set on a restart: the next frame rebases.
    restarted: bool,
}

impl SeqMapper {
    /// The sequence number of a frame the driver numbered `driver_seq`, and
    /// how many frames are missing before it.
    fn map(&mut self, driver_seq: u64, t_ns: u64, period_ns: f64) -> (u64, u64) {
        let Some((last_seq, last_t)) = self.last else {
            self.last = Some((driver_seq, t_ns));
            return (driver_seq, 0);
        };
        if self.restarted || self.base + driver_seq <= last_seq {
            // Estimate the frames missed while the stream was down from the time that passed.
            let periods = (t_ns.saturating_sub(last_t) as f64 / period_ns).round() as u64;
            let missed = periods.max(1) - 1;
            self.base = (last_seq + 1 + missed).saturating_sub(driver_seq);
            self.restarted = false;
        }
        let seq = self.base + driver_seq;
        self.last = Some((seq, t_ns));
        (seq, seq.saturating_sub(last_seq + 1))
    }
}

/// The frame bytes of a dequeued buffer, or `None` for a short or empty one.
fn payload(neg: &Negotiated, used: &[u8]) -> Option<Vec<u8>> {
    match neg.format {
        PixelFormat::Mjpeg => (used.len() > 2 && used[..2] == [0xFF, 0xD8]).then(|| used.to_vec()),
        _ => {
            let row = neg.format.frame_len(neg.width, 1)?;
            let stride = neg.stride as usize;
            if used.len() < stride * (neg.height as usize - 1) + row {
                return None;
            }
            if stride == row {
                return Some(used[..row * neg.height as usize].to_vec());
            }
            Some(
                used.chunks(stride)
                    .take(neg.height as usize)
                    .flat_map(|r| &r[..row])
                    .copied()
                    .collect(),
            )
        }
    }
}

fn open_device(path: &Path, spec: &CaptureSpec) -> Result<(Device, Negotiated), DeviceError> {
    if !path.exists() {
        return Err(DeviceError::Missing {
            path: path.to_path_buf(),
        });
    }
    let dev = Device::with_path(path).map_err(|e| DeviceError::from_io(path, "open", e))?;
    let caps = dev
        .query_caps()
        .map_err(|e| DeviceError::from_io(path, "QUERYCAP", e))?;
    if !caps.capabilities.contains(CapFlags::VIDEO_CAPTURE)
        || !caps.capabilities.contains(CapFlags::STREAMING)
    {
        return Err(DeviceError::NotCapture {
            path: path.to_path_buf(),
            hint: if caps.capabilities.contains(CapFlags::META_CAPTURE) {
                "; this is a UVC metadata node: use the ...-video-index0 link"
            } else {
                ""
            },
            card: caps.card,
            driver: caps.driver,
        });
    }
    let negotiated = negotiate(&dev, path, spec)?;
    Ok((dev, negotiated))
}

fn negotiate(dev: &Device, path: &Path, spec: &CaptureSpec) -> Result<Negotiated, DeviceError> {
    let bad = |message: String| DeviceError::Format {
        path: path.to_path_buf(),
        message,
    };
    if !matches!(spec.format, PixelFormat::Yuyv | PixelFormat::Mjpeg) {
        return Err(bad(format!(
            "cannot capture {:?}; the capture format must be YUYV or MJPEG",
            spec.format
        )));
    }
    let name = fourcc_of(spec.format);
    let want = Format::new(
        spec.width,
        spec.height,
        FourCC::new(name.as_bytes().try_into().expect("4 bytes")),
    );
    let got = dev
        .set_format(&want)
        .map_err(|e| DeviceError::from_io(path, "S_FMT", e))?;
    let offered = || {
        dev.enum_formats()
            .map(|f| {
                f.iter()
                    .map(|d| d.fourcc.str().unwrap_or("????").to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default()
    };
    if got.fourcc != want.fourcc {
        return Err(bad(format!(
            "asked for {name} {}x{}, the driver chose {} {}x{} (it offers: {})",
            spec.width,
            spec.height,
            got.fourcc.str().unwrap_or("????"),
            got.width,
            got.height,
            offered()
        )));
    }
    if (got.width, got.height) != (spec.width, spec.height) {
        return Err(bad(format!(
            "asked for {name} {}x{}, the driver chose {}x{}; `visroad cameras list` shows the sizes it offers",
            spec.width, spec.height, got.width, got.height
        )));
    }
    let row = spec.format.frame_len(spec.width, 1).unwrap_or(0) as u32;
    if row > 0 && got.stride < row {
        return Err(bad(format!(
            "driver reports {} bytes per row for {name} {}x{}, fewer than {row}",
            got.stride, spec.width, spec.height
        )));
    }
    let interval = Fraction::new(1000, (spec.fps * 1000.0).round() as u32);
    let fps = match dev.set_params(&Parameters::new(interval)) {
        Ok(p) if p.interval.numerator > 0 => {
            Some(f64::from(p.interval.denominator) / f64::from(p.interval.numerator))
        }
        Ok(_) => None,
        Err(e) => {
            tracing::warn!(camera = %path.display(), error = %e, "cannot set the frame rate");
            None
        }
    };
    if let Some(f) = fps.filter(|f| (f - spec.fps).abs() > 0.01 * spec.fps) {
        tracing::warn!(camera = %path.display(), asked = spec.fps, got = f, "driver chose another frame rate");
    }
    Ok(Negotiated {
        format: spec.format,
        width: got.width,
        height: got.height,
        stride: got.stride.max(row),
        fps,
    })
}

impl FrameSource for V4l2Camera {
    fn name(&self) -> &str {
        &self.name
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
        match self.pending.take() {
            Some(frame) => Ok(Some(frame)),
            None => self.capture(),
        }
    }
}

impl Drop for V4l2Camera {
    fn drop(&mut self) {
        self.stop_stream();
        tracing::debug!(camera = %self.name, stats = ?self.stats, "camera closed");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> CaptureSpec {
        CaptureSpec {
            width: 640,
            height: 480,
            format: PixelFormat::Yuyv,
            fps: 30.0,
            buffers: 4,
            timeout: Duration::from_millis(500),
            reopen_attempts: 2,
        }
    }

    #[test]
    fn a_missing_device_is_named() {
        let e = V4l2Camera::open(Path::new("/dev/v4l/by-id/usb-none-video-index0"), &spec())
            .err()
            .unwrap();
        assert!(
            matches!(e, FrameError::Device(DeviceError::Missing { .. })),
            "{e}"
        );
        assert!(
            e.to_string()
                .contains("/dev/v4l/by-id/usb-none-video-index0"),
            "{e}"
        );
    }

    #[test]
    fn a_file_that_is_no_camera_is_refused_naming_it() {
        let tmp = std::env::temp_dir().join(format!("visroad-notcam-{}", std::process::id()));
        std::fs::write(&tmp, b"").unwrap();
        let e = V4l2Camera::open(&tmp, &spec()).err().unwrap().to_string();
        std::fs::remove_file(&tmp).unwrap();
        assert!(
            e.contains(&tmp.display().to_string()) && e.contains("not a V4L2 device"),
            "{e}"
        );
    }

    #[test]
    fn sequence_numbers_keep_growing_across_restarts() {
        let p = 33_333_333.0;
        let mut m = SeqMapper::default();
        assert_eq!(m.map(5, 1_000_000_000, p), (5, 0));
        assert_eq!(m.map(6, 1_033_333_333, p), (6, 0));
        assert_eq!(m.map(9, 1_133_333_333, p), (9, 2), "a driver gap");
        // Reopened after 10 periods: the driver counts from 0 again.
        m.restarted = true;
        assert_eq!(m.map(0, 1_466_666_666, p), (19, 9));
        assert_eq!(m.map(1, 1_500_000_000, p), (20, 0));
        // A silent restart (count went back) is detected too.
        assert_eq!(m.map(0, 1_533_333_333, p), (21, 0));
    }

    #[test]
    fn payload_slices_to_bytes_used_and_drops_padding() {
        let neg = Negotiated {
            format: PixelFormat::Yuyv,
            width: 2,
            height: 2,
            stride: 6,
            fps: None,
        };
        let buf = [1, 2, 3, 4, 0, 0, 5, 6, 7, 8, 0, 0, 9, 9];
        assert_eq!(
            payload(&neg, &buf[..12]).unwrap(),
            vec![1, 2, 3, 4, 5, 6, 7, 8]
        );
        assert_eq!(
            payload(&neg, &buf[..10]).unwrap(),
            vec![1, 2, 3, 4, 5, 6, 7, 8]
        );
        assert!(
            payload(&neg, &buf[..9]).is_none(),
            "a short frame is skipped"
        );
        let mjpeg = Negotiated {
            format: PixelFormat::Mjpeg,
            ..neg
        };
        assert_eq!(payload(&mjpeg, &[0xFF, 0xD8, 7, 0, 0]).unwrap().len(), 5);
        assert!(payload(&mjpeg, &[0, 0, 0]).is_none());
    }
}
