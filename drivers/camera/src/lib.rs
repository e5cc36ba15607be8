//! Camera side of visroad: the frame types every source produces and the
//! [`FrameSource`] trait that V4L2 capture, recording playback, image-folder
//! datasets and the simulator implement.
//!
//! This crate knows nothing of learning or planning; it only moves pixels.

mod frame;
mod gray;

pub use frame::{Frame, FrameError, FrameSource, PixelFormat};
pub use gray::GrayImage;
