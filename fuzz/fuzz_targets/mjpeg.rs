//! The MJPEG frame decoder as a camera frame reaches it
//! (`visroad::vision::to_gray` and `to_picture` on an MJPEG `Frame`): the
//! first two bytes are the frame's declared width and height (what the
//! camera negotiated), the rest the JPEG stream, with or without its
//! Huffman tables. Nothing may panic; a stream that disagrees with the
//! declared size is an error.

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad_camera::{Frame, PixelFormat};

fuzz_target!(|data: &[u8]| {
    let [w, h, jpeg @ ..] = data else {
        return;
    };
    let frame = Frame {
        seq: 0,
        t_ns: 0,
        format: PixelFormat::Mjpeg,
        width: u32::from(*w),
        height: u32::from(*h),
        data: jpeg.to_vec(),
    };
    let _ = visroad::vision::to_gray(&frame);
    let _ = visroad::vision::to_picture(&frame);
});
