//! A still image in whichever colour layout it came in: what a dataset
//! file, a background plate or a goal image holds before the front end
//! converts it to its configured colour space.

use crate::gray::GrayImage;
use crate::rgb::RgbImage;

/// A gray or an RGB image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Picture {
    Gray(GrayImage),
    Rgb(RgbImage),
}

impl Picture {
    pub fn width(&self) -> u32 {
        match self {
            Self::Gray(g) => g.width(),
            Self::Rgb(c) => c.width(),
        }
    }

    pub fn height(&self) -> u32 {
        match self {
            Self::Gray(g) => g.height(),
            Self::Rgb(c) => c.height(),
        }
    }

    /// 1 for gray, 3 for RGB.
    pub fn channels(&self) -> usize {
        match self {
            Self::Gray(_) => 1,
            Self::Rgb(_) => 3,
        }
    }

    /// The raw bytes: one per pixel, or R, G, B per pixel.
    pub fn bytes(&self) -> &[u8] {
        match self {
            Self::Gray(g) => g.pixels(),
            Self::Rgb(c) => c.pixels(),
        }
    }

    /// The picture as gray (BT.601 luma of a colour one).
    pub fn to_gray(&self) -> GrayImage {
        match self {
            Self::Gray(g) => g.clone(),
            Self::Rgb(c) => c.to_gray(),
        }
    }
}

impl From<GrayImage> for Picture {
    fn from(g: GrayImage) -> Self {
        Self::Gray(g)
    }
}

impl From<RgbImage> for Picture {
    fn from(c: RgbImage) -> Self {
        Self::Rgb(c)
    }
}
