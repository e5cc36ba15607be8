//! An owned 8-bit RGB image (R, G, B interleaved, row-major): what colour
//! cameras, colour datasets and the colour simulator hand the front end.

use crate::frame::FrameError;
use crate::gray::GrayImage;

/// Row-major interleaved RGB pixels, `data.len() == 3 * width * height`.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl RgbImage {
    /// A black image of the given size.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            data: vec![0; 3 * width as usize * height as usize],
        }
    }

    /// Wraps existing pixels; the length must be `3 * width * height`.
    pub fn from_vec(width: u32, height: u32, data: Vec<u8>) -> Result<Self, FrameError> {
        let expected = 3 * width as usize * height as usize;
        if data.len() != expected {
            return Err(FrameError::Length {
                what: "rgb8 image",
                expected,
                actual: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// A neutral colour image with `gray`'s values in all three channels.
    pub fn from_gray(gray: &GrayImage) -> Self {
        let data = gray.pixels().iter().flat_map(|&v| [v, v, v]).collect();
        Self {
            width: gray.width(),
            height: gray.height(),
            data,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// R, G, B of each pixel in turn.
    pub fn pixels(&self) -> &[u8] {
        &self.data
    }

    pub fn pixels_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    pub fn into_vec(self) -> Vec<u8> {
        self.data
    }

    /// The BT.601 luma of every pixel.
    pub fn to_gray(&self) -> GrayImage {
        let px = self
            .data
            .chunks_exact(3)
            .map(|p| luma(p[0], p[1], p[2]))
            .collect();
        GrayImage::from_vec(self.width, self.height, px).expect("one luma per pixel")
    }
}

impl std::fmt::Debug for RgbImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RgbImage({}x{})", self.width, self.height)
    }
}

/// BT.601 luma in integer arithmetic (weights 77/150/29 of 256).
pub fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((77 * r as u32 + 150 * g as u32 + 29 * b as u32 + 128) >> 8) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_vec_checks_the_length_of_three_channels() {
        assert!(RgbImage::from_vec(4, 3, vec![0; 36]).is_ok());
        let err = RgbImage::from_vec(4, 3, vec![0; 12]).unwrap_err();
        assert!(err.to_string().contains("expected 36"), "{err}");
    }

    #[test]
    fn gray_round_trips_and_pure_colours_have_their_luma() {
        let g = GrayImage::from_vec(3, 1, vec![0, 128, 255]).unwrap();
        assert_eq!(RgbImage::from_gray(&g).to_gray(), g);
        let rgb = RgbImage::from_vec(2, 1, vec![255, 0, 0, 0, 0, 255]).unwrap();
        assert_eq!(rgb.to_gray().pixels(), &[77, 29]);
    }
}
