//! What can go wrong between a raw frame and the feature vector: frames of
//! the wrong size or length, pairs that do not match, undecodable MJPEG,
//! gray input where the configuration compares colour.

use visroad_camera::FrameError;

#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    #[error("{what} is {actual_w}x{actual_h}, expected {expected_w}x{expected_h}")]
    Size {
        what: String,
        expected_w: u32,
        expected_h: u32,
        actual_w: u32,
        actual_h: u32,
    },
    #[error("frame pair of different sizes: camera 0 is {w0}x{h0}, camera 1 is {w1}x{h1}")]
    PairMismatch { w0: u32, h0: u32, w1: u32, h1: u32 },
    #[error(transparent)]
    Frame(#[from] FrameError),
    #[error("{what}: {source}")]
    Input {
        what: String,
        /// Boxed: the error stays small on the frame path's `Result`s.
        source: Box<FrameError>,
    },
    #[error(
        "{what} is gray, but vision.color = \"rgb\" compares colour; give colour frames or set vision.color = \"gray\""
    )]
    GrayInColour { what: String },
    #[error("frame has {actual} colour channels, but the background model has {expected}")]
    Channels { expected: usize, actual: usize },
    #[error("corrupt MJPEG frame: {0}")]
    Mjpeg(String),
}

impl VisionError {
    /// A gray `what` where the configuration compares colour.
    pub fn gray_in_colour(what: impl Into<String>) -> Self {
        Self::GrayInColour { what: what.into() }
    }

    /// A size error for `what` (e.g. "camera 1 frame").
    pub fn size(what: impl Into<String>, expected: (u32, u32), actual: (u32, u32)) -> Self {
        Self::Size {
            what: what.into(),
            expected_w: expected.0,
            expected_h: expected.1,
            actual_w: actual.0,
            actual_h: actual.1,
        }
    }
}
