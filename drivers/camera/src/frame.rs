//! Frames as sources deliver them (raw bytes in a pixel format, with a
//! monotonic capture timestamp and a sequence number), and the trait that
//! every source implements.

/// Pixel layouts a source may deliver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PixelFormat {
    /// One byte per pixel.
    Gray8,
    /// Three bytes per pixel, R, G, B.
    Rgb8,
    /// YUYV 4:2:2 (YUY2): two bytes per pixel.
    Yuyv,
    /// Motion-JPEG: one compressed JPEG image per frame.
    Mjpeg,
}

impl PixelFormat {
    /// Bytes a `width x height` frame occupies, or `None` for compressed formats.
    pub fn frame_len(self, width: u32, height: u32) -> Option<usize> {
        let px = width as usize * height as usize;
        match self {
            Self::Gray8 => Some(px),
            Self::Rgb8 => Some(px * 3),
            Self::Yuyv => Some(px * 2),
            Self::Mjpeg => None,
        }
    }
}

/// One captured frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Sequence number as the source counts frames (gaps mean drops).
    pub seq: u64,
    /// Monotonic capture time in nanoseconds.
    pub t_ns: u64,
    pub format: PixelFormat,
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Frame {
    /// A `Gray8` frame holding `img`'s pixels.
    pub fn from_gray(seq: u64, t_ns: u64, img: &crate::GrayImage) -> Self {
        Self {
            seq,
            t_ns,
            format: PixelFormat::Gray8,
            width: img.width(),
            height: img.height(),
            data: img.pixels().to_vec(),
        }
    }

    /// A `Gray8` or `Rgb8` frame holding `pic`'s pixels.
    pub fn from_picture(seq: u64, t_ns: u64, pic: &crate::Picture) -> Self {
        let format = match pic {
            crate::Picture::Gray(_) => PixelFormat::Gray8,
            crate::Picture::Rgb(_) => PixelFormat::Rgb8,
        };
        Self {
            seq,
            t_ns,
            format,
            width: pic.width(),
            height: pic.height(),
            data: pic.bytes().to_vec(),
        }
    }

    /// Checks that the byte length fits the format and size.
    pub fn validate(&self) -> Result<(), FrameError> {
        match self.format.frame_len(self.width, self.height) {
            Some(expected) if expected != self.data.len() => Err(FrameError::Length {
                what: "frame",
                expected,
                actual: self.data.len(),
            }),
            _ if self.data.is_empty() => Err(FrameError::Length {
                what: "frame",
                expected: 1,
                actual: 0,
            }),
            _ => Ok(()),
        }
    }
}

/// Errors of frames and sources.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("{what} has {actual} bytes, expected {expected}")]
    Length {
        what: &'static str,
        expected: usize,
        actual: usize,
    },
    #[error("frame is {actual_w}x{actual_h}, expected {expected_w}x{expected_h}")]
    Size {
        expected_w: u32,
        expected_h: u32,
        actual_w: u32,
        actual_h: u32,
    },
    #[error("{source_name}: {message}")]
    Source {
        source_name: String,
        message: String,
    },
    #[error("{what}: {message}")]
    Decode { what: &'static str, message: String },
    #[error(
        "{source_name}: frame timestamp {t_ns} ns is not after the previous one ({prev_ns} ns); frames must carry monotonic capture times"
    )]
    NonMonotonic {
        source_name: String,
        prev_ns: u64,
        t_ns: u64,
    },
    #[error(transparent)]
    Device(#[from] crate::v4l2::DeviceError),
}

/// Anything that yields frames one after another: a camera, a recording, a
/// dataset folder, the simulator.
pub trait FrameSource {
    /// A human-readable name (device path, file, "sim cam0").
    fn name(&self) -> &str;
    /// The next frame, or `None` at the end of a finite source.
    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(format: PixelFormat, len: usize) -> Frame {
        Frame {
            seq: 0,
            t_ns: 0,
            format,
            width: 4,
            height: 2,
            data: vec![0; len],
        }
    }

    #[test]
    fn validate_checks_lengths_per_format() {
        assert!(frame(PixelFormat::Gray8, 8).validate().is_ok());
        assert!(frame(PixelFormat::Yuyv, 16).validate().is_ok());
        assert!(frame(PixelFormat::Rgb8, 23).validate().is_err());
        assert!(frame(PixelFormat::Mjpeg, 100).validate().is_ok());
        assert!(frame(PixelFormat::Mjpeg, 0).validate().is_err());
    }

    #[test]
    fn from_gray_keeps_pixels_and_stamps() {
        let img = crate::GrayImage::from_vec(4, 2, (0..8).collect()).unwrap();
        let f = Frame::from_gray(3, 9, &img);
        assert_eq!(
            (f.seq, f.t_ns, f.format, f.width, f.height),
            (3, 9, PixelFormat::Gray8, 4, 2)
        );
        assert_eq!(f.data, img.pixels());
        assert!(f.validate().is_ok());
    }
}
