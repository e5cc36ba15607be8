//! Camera side of visroad: the frame types every source produces and the
//! [`FrameSource`] trait that V4L2 capture, recording playback, image-folder
//! datasets and the simulator implement; V4L2 capture itself, one thread per
//! camera, and the pairing of two cameras' frames by capture time;
//! [`contract`] is the check every implementation is tested against.
//!
//! This crate knows nothing of learning or planning; it only moves pixels.

pub mod clock;
pub mod contract;
mod frame;
mod gray;
pub mod pairing;
mod picture;
mod rgb;
mod seq;
mod thread;
pub mod v4l2;

pub use frame::{Frame, FrameError, FrameSource, PixelFormat};
pub use gray::GrayImage;
pub use picture::Picture;
pub use rgb::{RgbImage, luma};
pub use seq::SeqTracker;
pub use thread::{CaptureStopper, CaptureThread};
