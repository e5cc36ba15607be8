//! Downscaled silhouettes of the training pairs, one bit per cell (set where
//! the arm fills at least `min_fill` of it), for the roadmap's visual
//! obstacle checks: 2 × 220 × 165 bits ≈ 9 KB per training configuration.

/// Bit-packed silhouettes of `len()` pairs, two cameras each.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Silhouettes {
    pub width: u32,
    pub height: u32,
    /// Per image, `words_per_image` u64 words, row-major bits (bit i of the image is
    /// bit `i % 64` of word `i / 64`); images in pair order, camera 0 first.
    pub words: Vec<u64>,
}

impl Silhouettes {
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            words: Vec::new(),
        }
    }

    pub fn words_per_image(&self) -> usize {
        (self.width as usize * self.height as usize).div_ceil(64)
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.words.len() / (2 * self.words_per_image()).max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// Appends one pair from per-cell fill fractions (each `width × height`).
    pub fn push(&mut self, fills: [&[f32]; 2], min_fill: f32) {
        let wpi = self.words_per_image();
        for fill in fills {
            let start = self.words.len();
            self.words.resize(start + wpi, 0);
            for (i, &f) in fill.iter().enumerate() {
                if f >= min_fill && f > 0.0 {
                    self.words[start + i / 64] |= 1 << (i % 64);
                }
            }
        }
    }

    /// The bits of camera `cam` of pair `k`.
    pub fn image(&self, k: usize, cam: usize) -> &[u64] {
        let wpi = self.words_per_image();
        let start = (2 * k + cam) * wpi;
        &self.words[start..start + wpi]
    }

    /// Whether cell (x, y) of camera `cam` of pair `k` is part of the arm.
    pub fn get(&self, k: usize, cam: usize, x: u32, y: u32) -> bool {
        let i = (y * self.width + x) as usize;
        self.image(k, cam)[i / 64] >> (i % 64) & 1 == 1
    }

    /// Keeps pairs `idx`, in that order.
    pub fn select(&self, idx: &[usize]) -> Self {
        let mut out = Self::new(self.width, self.height);
        for &k in idx {
            for cam in 0..2 {
                out.words.extend_from_slice(self.image(k, cam));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Silhouettes;

    #[test]
    fn bits_round_trip_with_the_fill_threshold() {
        let (w, h) = (13u32, 7u32);
        let a: Vec<f32> = (0..w * h)
            .map(|i| {
                if i % 5 == 0 {
                    0.8
                } else if i % 7 == 0 {
                    0.3
                } else {
                    0.0
                }
            })
            .collect();
        let b: Vec<f32> = a.iter().rev().copied().collect();
        let mut s = Silhouettes::new(w, h);
        s.push([&a, &b], 0.5);
        s.push([&b, &a], 0.5);
        assert_eq!(s.len(), 2);
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                assert_eq!(s.get(0, 0, x, y), a[i] >= 0.5);
                assert_eq!(s.get(0, 1, x, y), b[i] >= 0.5);
                assert_eq!(s.get(1, 0, x, y), b[i] >= 0.5);
            }
        }
        assert_eq!(s.select(&[1]).image(0, 1), s.image(1, 1));
    }
}
