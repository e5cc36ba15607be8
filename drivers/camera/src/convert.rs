//! Frames of any pixel format to the 8-bit gray the vision front end and the
//! image-folder datasets use, and gray images back to frames.

use crate::frame::{Frame, FrameError, PixelFormat};
use crate::gray::GrayImage;
use crate::mjpeg;

/// BT.601 luma in integer arithmetic (weights 77/150/29 of 256).
pub fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((77 * r as u32 + 150 * g as u32 + 29 * b as u32 + 128) >> 8) as u8
}

impl Frame {
    /// A `Gray8` frame holding `img`'s pixels.
    pub fn from_gray(seq: u64, t_ns: u64, img: &GrayImage) -> Self {
        Self {
            seq,
            t_ns,
            format: PixelFormat::Gray8,
            width: img.width(),
            height: img.height(),
            data: img.pixels().to_vec(),
        }
    }

    /// The frame as gray: the Y channel of YUYV, BT.601 luma of RGB, the
    /// decoded luma of MJPEG.
    pub fn to_gray(&self) -> Result<GrayImage, FrameError> {
        self.validate()?;
        let (w, h) = (self.width, self.height);
        match self.format {
            PixelFormat::Gray8 => GrayImage::from_vec(w, h, self.data.clone()),
            PixelFormat::Yuyv => {
                GrayImage::from_vec(w, h, self.data.iter().step_by(2).copied().collect())
            }
            PixelFormat::Rgb8 => GrayImage::from_vec(
                w,
                h,
                self.data
                    .chunks_exact(3)
                    .map(|p| luma(p[0], p[1], p[2]))
                    .collect(),
            ),
            PixelFormat::Mjpeg => mjpeg::decode_gray(&self.data, w, h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(format: PixelFormat, data: Vec<u8>) -> Frame {
        Frame {
            seq: 3,
            t_ns: 9,
            format,
            width: 2,
            height: 2,
            data,
        }
    }

    #[test]
    fn each_format_becomes_gray() {
        let yuyv = frame(PixelFormat::Yuyv, vec![10, 128, 20, 128, 30, 1, 40, 2]);
        assert_eq!(yuyv.to_gray().unwrap().pixels(), &[10, 20, 30, 40]);
        let rgb = frame(
            PixelFormat::Rgb8,
            vec![255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 0, 255],
        );
        assert_eq!(rgb.to_gray().unwrap().pixels(), &[255, 0, 77, 29]);
        let gray = GrayImage::from_vec(2, 2, vec![1, 2, 3, 4]).unwrap();
        let f = Frame::from_gray(3, 9, &gray);
        assert_eq!(f, frame(PixelFormat::Gray8, vec![1, 2, 3, 4]));
        assert_eq!(f.to_gray().unwrap(), gray);
    }

    #[test]
    fn wrong_lengths_and_garbage_are_errors() {
        assert!(frame(PixelFormat::Yuyv, vec![0; 7]).to_gray().is_err());
        assert!(frame(PixelFormat::Mjpeg, vec![1, 2, 3]).to_gray().is_err());
    }

    #[test]
    fn luma_of_pure_colours() {
        assert_eq!(luma(255, 255, 255), 255);
        assert_eq!(luma(0, 0, 0), 0);
        assert_eq!(luma(255, 0, 0), 77);
    }
}
