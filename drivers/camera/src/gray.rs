//! An owned 8-bit grayscale image: the unit the vision front end and the
//! simulator exchange.

use crate::frame::FrameError;

/// Row-major 8-bit grayscale pixels, `data.len() == width * height`.
#[derive(Clone, PartialEq, Eq)]
pub struct GrayImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl GrayImage {
    /// A black image of the given size.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            data: vec![0; width as usize * height as usize],
        }
    }

    /// Wraps existing pixels; the length must be `width * height`.
    pub fn from_vec(width: u32, height: u32, data: Vec<u8>) -> Result<Self, FrameError> {
        let expected = width as usize * height as usize;
        if data.len() != expected {
            return Err(FrameError::Length {
                what: "gray8 image",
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

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn pixels(&self) -> &[u8] {
        &self.data
    }

    pub fn pixels_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    pub fn into_vec(self) -> Vec<u8> {
        self.data
    }

    /// Fraction of pixels that are non-zero (the coverage of a mask).
    pub fn nonzero_fraction(&self) -> f64 {
        if self.data.is_empty() {
            return 0.0;
        }
        count_nonzero(&self.data) as f64 / self.data.len() as f64
    }
}

/// Non-zero bytes of `data`, counted in byte lanes that are summed every
/// 255 steps (before they could wrap), so the count vectorises 16 or 32
/// bytes a step rather than widening every byte to a 64-bit counter.
fn count_nonzero(data: &[u8]) -> usize {
    const LANES: usize = 32;
    let mut chunks = data.chunks_exact(LANES);
    let mut total = 0;
    loop {
        let mut lanes = [0u8; LANES];
        let mut steps = 0;
        for chunk in chunks.by_ref().take(255) {
            for (l, &p) in lanes.iter_mut().zip(chunk) {
                *l += (p != 0) as u8;
            }
            steps += 1;
        }
        total += lanes.iter().map(|&l| l as usize).sum::<usize>();
        if steps < 255 {
            break;
        }
    }
    total + chunks.remainder().iter().filter(|&&p| p != 0).count()
}

impl std::fmt::Debug for GrayImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GrayImage({}x{})", self.width, self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_vec_checks_length() {
        assert!(GrayImage::from_vec(4, 3, vec![0; 12]).is_ok());
        let err = GrayImage::from_vec(4, 3, vec![0; 11]).unwrap_err();
        assert!(err.to_string().contains("expected 12"), "{err}");
    }

    #[test]
    fn counting_in_byte_lanes_agrees_with_a_plain_count_at_every_boundary() {
        // Around the 32-byte chunks and the 255 steps (8160 bytes) after
        // which the lanes are emptied.
        for len in [0, 1, 31, 32, 33, 8159, 8160, 8161, 16320, 16321, 70_001] {
            let data: Vec<u8> = (0..len)
                .map(|i| if i % 7 < 4 { (i % 251) as u8 } else { 0 })
                .collect();
            let plain = data.iter().filter(|&&p| p != 0).count();
            assert_eq!(count_nonzero(&data), plain, "length {len}");
        }
        assert_eq!(count_nonzero(&[255; 9000]), 9000);
    }

    #[test]
    fn coverage_counts_nonzero() {
        let img = GrayImage::from_vec(2, 2, vec![0, 255, 0, 1]).unwrap();
        assert_eq!(img.nonzero_fraction(), 0.5);
    }
}
