//! V4L2 capture with the `v4l` crate: devices listed with their formats,
//! opened by path (prefer `/dev/v4l/by-id/...`), a format negotiated and
//! checked, and frames streamed from MMAP buffers.
//!
//! The crate's stream has sharp edges this module works around (see
//! `ECOSYSTEM.md` §2.4): buffers are sliced to `bytesused`; a timed-out
//! stream is stopped and the device reopened, because the crate's retry after
//! a timeout re-queues a buffer the kernel owns; `EINTR` restarts the stream
//! (capture threads block signals, so it should not happen); and the stream
//! is stopped explicitly before it is dropped, since its `Drop` panics when
//! `STREAMOFF` fails.

mod camera;
mod error;
mod list;

pub use camera::{CaptureSpec, CaptureStats, Negotiated, V4l2Camera};
pub use error::DeviceError;
pub use list::{DeviceInfo, FormatInfo, list_devices};
