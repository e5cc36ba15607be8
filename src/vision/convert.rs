//! Frames as cameras deliver them (gray, RGB8, YUYV, MJPEG) to the 8-bit
//! grayscale images the rest of the front end works on. Lengths are checked
//! before any pixel is read.

use visroad_camera::{Frame, GrayImage, PixelFormat};

use super::VisionError;
use super::mjpeg;
use super::subtractor::check_size;
use crate::imageio::luma;

/// The frame as gray: the luma plane of YUYV, BT.601 luma of RGB, decoded
/// MJPEG (with the standard Huffman tables when the frame omits them).
pub fn to_gray(frame: &Frame) -> Result<GrayImage, VisionError> {
    frame.validate()?;
    if frame.format == PixelFormat::Mjpeg {
        // Sized by the decoder, which checks the stream against the header.
        return mjpeg::decode_gray(&frame.data, frame.width, frame.height);
    }
    let mut img = GrayImage::new(frame.width, frame.height);
    to_gray_into(frame, &mut img)?;
    Ok(img)
}

/// [`to_gray`] into `out`, which must have the frame's size (the online
/// front end converts into buffers it keeps, so a frame costs no allocation).
pub fn to_gray_into(frame: &Frame, out: &mut GrayImage) -> Result<(), VisionError> {
    frame.validate()?;
    let (w, h) = (frame.width, frame.height);
    check_size("gray image buffer", out, w, h)?;
    let data = &frame.data;
    let px = out.pixels_mut();
    match frame.format {
        PixelFormat::Gray8 => px.copy_from_slice(data),
        PixelFormat::Rgb8 => {
            for (o, p) in px.iter_mut().zip(data.chunks_exact(3)) {
                *o = luma(p[0], p[1], p[2]);
            }
        }
        // Y0 U Y1 V: the even bytes are the luma of consecutive pixels.
        PixelFormat::Yuyv => {
            for (o, &y) in px.iter_mut().zip(data.iter().step_by(2)) {
                *o = y;
            }
        }
        PixelFormat::Mjpeg => {
            let img = mjpeg::decode_gray(data, w, h)?;
            check_size("decoded MJPEG frame", &img, w, h)?;
            px.copy_from_slice(img.pixels());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(format: PixelFormat, w: u32, h: u32, data: Vec<u8>) -> Frame {
        Frame {
            seq: 0,
            t_ns: 0,
            format,
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn gray_rgb_and_yuyv_give_the_luma() {
        let g = to_gray(&frame(PixelFormat::Gray8, 2, 1, vec![7, 9])).unwrap();
        assert_eq!(g.pixels(), &[7, 9]);
        let rgb = to_gray(&frame(
            PixelFormat::Rgb8,
            2,
            1,
            vec![255, 0, 0, 255, 255, 255],
        ))
        .unwrap();
        assert_eq!(rgb.pixels(), &[77, 255]);
        let yuyv = to_gray(&frame(PixelFormat::Yuyv, 2, 1, vec![10, 128, 20, 128])).unwrap();
        assert_eq!(yuyv.pixels(), &[10, 20]);
    }

    #[test]
    fn truncated_buffers_name_expected_and_actual_length() {
        for (format, len, expected) in [
            (PixelFormat::Gray8, 11, 12),
            (PixelFormat::Rgb8, 35, 36),
            (PixelFormat::Yuyv, 23, 24),
        ] {
            let err = to_gray(&frame(format, 4, 3, vec![0; len])).unwrap_err();
            let msg = err.to_string();
            assert!(
                msg.contains(&format!("{len} bytes"))
                    && msg.contains(&format!("expected {expected}")),
                "{format:?}: {msg}"
            );
        }
    }
}
