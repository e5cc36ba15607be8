//! The front end's working image: the frame in the configured colour space,
//! one plane per channel. Planar rather than interleaved because every
//! per-pixel test compares one channel of 64 pixels at a time, and the
//! subtractors' models are stored plane by plane too.

use visroad_camera::GrayImage;

/// `channels` planes of `width * height` bytes, one after the other.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Planes {
    width: u32,
    height: u32,
    channels: usize,
    data: Vec<u8>,
}

impl Planes {
    /// Black planes of the given size.
    pub fn new(width: u32, height: u32, channels: usize) -> Self {
        Self {
            width,
            height,
            channels,
            data: vec![0; channels * width as usize * height as usize],
        }
    }

    /// One plane holding `gray`'s pixels.
    pub fn from_gray(gray: &GrayImage) -> Self {
        Self {
            width: gray.width(),
            height: gray.height(),
            channels: 1,
            data: gray.pixels().to_vec(),
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Pixels per plane.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Plane `c`.
    pub fn plane(&self, c: usize) -> &[u8] {
        let n = self.len();
        &self.data[c * n..(c + 1) * n]
    }

    /// All planes, plane 0 first.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Re-shapes the buffer for `channels` planes (keeps the allocation
    /// when the size does not change).
    pub fn reshape(&mut self, channels: usize) {
        self.channels = channels;
        self.data.resize(channels * self.len(), 0);
    }

    /// Sum over the channels of pixel `i`.
    #[inline]
    pub fn sum_at(&self, i: usize) -> u32 {
        let n = self.len();
        (0..self.channels)
            .map(|c| self.data[c * n + i] as u32)
            .sum()
    }
}
