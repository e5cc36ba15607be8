//! Bit-packed binary silhouettes: one bit per cell of a downscaled view
//! (220x165 by default), row-major, cell i in bit `i % 64` of word `i / 64`,
//! rows packed back to back. 36300 cells take 568 words (4.5 KB), so a
//! roadmap can keep every node's silhouette in both views in memory and the
//! visual obstacle test is a word-wise AND.
//! The layout is the model file's (`learn::Silhouettes`, every node's
//! pair); [`PackedMask`] is one image, an obstacle's, which is dilated.

/// A mask whose size or words do not fit together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MaskError {
    #[error("a {width}x{height} mask needs {expected} values, got {got}")]
    Length {
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },
    #[error("a {width}x{height} mask has bits set beyond its last cell")]
    Padding { width: u32, height: u32 },
    #[error("mask size {width}x{height} must be at least 1x1")]
    Empty { width: u32, height: u32 },
    #[error("{words} words are not a whole number of {width}x{height} silhouette pairs")]
    Pairs {
        width: u32,
        height: u32,
        words: usize,
    },
}

/// A binary image of `width x height` cells packed 64 to a word.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PackedMask {
    width: u32,
    height: u32,
    words: Vec<u64>,
}

fn word_count(width: u32, height: u32) -> usize {
    (width as usize * height as usize).div_ceil(64)
}

impl PackedMask {
    /// All cells clear.
    pub fn empty(width: u32, height: u32) -> Result<Self, MaskError> {
        if width == 0 || height == 0 {
            return Err(MaskError::Empty { width, height });
        }
        Ok(Self {
            width,
            height,
            words: vec![0; word_count(width, height)],
        })
    }

    /// Cells where `set(x, y)` holds.
    pub fn from_fn(
        width: u32,
        height: u32,
        mut set: impl FnMut(u32, u32) -> bool,
    ) -> Result<Self, MaskError> {
        let mut m = Self::empty(width, height)?;
        for y in 0..height {
            for x in 0..width {
                if set(x, y) {
                    let i = y as usize * width as usize + x as usize;
                    m.words[i / 64] |= 1 << (i % 64);
                }
            }
        }
        Ok(m)
    }

    /// From stored words (as [`PackedMask::words`] gives them), checking
    /// their number and that no bit beyond the last cell is set.
    pub fn from_words(width: u32, height: u32, words: Vec<u64>) -> Result<Self, MaskError> {
        if width == 0 || height == 0 {
            return Err(MaskError::Empty { width, height });
        }
        let expected = word_count(width, height);
        if words.len() != expected {
            return Err(MaskError::Length {
                width,
                height,
                expected,
                got: words.len(),
            });
        }
        let used = (width as usize * height as usize) % 64;
        if used != 0 && words[expected - 1] >> used != 0 {
            return Err(MaskError::Padding { width, height });
        }
        Ok(Self {
            width,
            height,
            words,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The packed cells: bit `i % 64` of word `i / 64` is cell `i = y * width + x`.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    pub fn get(&self, x: u32, y: u32) -> bool {
        let i = y as usize * self.width as usize + x as usize;
        self.words[i / 64] >> (i % 64) & 1 == 1
    }

    /// Number of set cells.
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Indices `[first, last]` of the words that have any bit set.
    pub fn occupied_words(&self) -> Option<(usize, usize)> {
        let first = self.words.iter().position(|&w| w != 0)?;
        let last = self.words.iter().rposition(|&w| w != 0)?;
        Some((first, last))
    }

    /// The cells set here and not in `other` (same size expected).
    pub fn minus(&self, other: &PackedMask) -> PackedMask {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        PackedMask {
            width: self.width,
            height: self.height,
            words: self
                .words
                .iter()
                .zip(&other.words)
                .map(|(a, b)| a & !b)
                .collect(),
        }
    }

    /// Dilation by a square of side `2 * radius + 1` cells (every cell within
    /// Chebyshev distance `radius` of a set cell becomes set).
    pub fn dilate(&self, radius: u32) -> PackedMask {
        if radius == 0 {
            return self.clone();
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let r = radius as usize;
        let cells: Vec<bool> = (0..w * h)
            .map(|i| self.words[i / 64] >> (i % 64) & 1 == 1)
            .collect();
        // Separable: a running count of set cells in the window, along rows then columns.
        let mut rows = vec![false; w * h];
        for y in 0..h {
            dilate_line(|x| cells[y * w + x], |x, v| rows[y * w + x] = v, w, r);
        }
        let mut out = vec![false; w * h];
        for x in 0..w {
            dilate_line(|y| rows[y * w + x], |y, v| out[y * w + x] = v, h, r);
        }
        PackedMask::from_fn(self.width, self.height, |x, y| {
            out[y as usize * w + x as usize]
        })
        .expect("size taken from a valid mask")
    }
}

/// 1-D dilation of `n` cells by `r` with a sliding window count.
fn dilate_line(get: impl Fn(usize) -> bool, mut set: impl FnMut(usize, bool), n: usize, r: usize) {
    let mut count = (0..r.min(n)).filter(|&i| get(i)).count();
    for i in 0..n {
        if i + r < n && get(i + r) {
            count += 1;
        }
        if i > r && get(i - r - 1) {
            count -= 1;
        }
        set(i, count > 0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_round_trips_and_checks_its_words() {
        let m = PackedMask::from_fn(220, 165, |x, y| (x * 7 + y * 3) % 11 == 0).unwrap();
        assert_eq!(m.words().len(), 568);
        for (x, y) in [(0, 0), (219, 164), (100, 37), (11, 0)] {
            assert_eq!(m.get(x, y), (x * 7 + y * 3) % 11 == 0);
        }
        let back = PackedMask::from_words(220, 165, m.words().to_vec()).unwrap();
        assert_eq!(back, m);
        assert!(matches!(
            PackedMask::from_words(220, 165, vec![0; 567]),
            Err(MaskError::Length { .. })
        ));
        let mut bad = m.words().to_vec();
        *bad.last_mut().unwrap() |= 1 << 63;
        assert!(matches!(
            PackedMask::from_words(220, 165, bad),
            Err(MaskError::Padding { .. })
        ));
        assert!(PackedMask::empty(0, 5).is_err());
    }

    #[test]
    fn occupied_words_span_the_set_cells() {
        let m = PackedMask::from_fn(40, 10, |x, y| (x, y) == (5, 2) || (x, y) == (1, 7)).unwrap();
        assert_eq!(m.count(), 2);
        assert_eq!(m.occupied_words(), Some((1, 4)));
        assert!(m.get(5, 2) && !m.get(6, 2));
        assert_eq!(PackedMask::empty(4, 3).unwrap().occupied_words(), None);
        let only = m.minus(&PackedMask::from_fn(40, 10, |x, _| x == 5).unwrap());
        assert!(only.get(1, 7) && !only.get(5, 2) && only.count() == 1);
    }

    #[test]
    fn dilation_is_a_square_clipped_at_the_borders() {
        let dot = PackedMask::from_fn(220, 165, |x, y| (x, y) == (10, 100)).unwrap();
        let d = dot.dilate(3);
        assert_eq!(d.count(), 49);
        for y in 0..165u32 {
            for x in 0..220u32 {
                let inside = x.abs_diff(10) <= 3 && y.abs_diff(100) <= 3;
                assert_eq!(d.get(x, y), inside, "({x}, {y})");
            }
        }
        let corner = PackedMask::from_fn(220, 165, |x, y| (x, y) == (219, 0)).unwrap();
        assert_eq!(corner.dilate(2).count(), 9);
        assert_eq!(dot.dilate(0), dot);
    }
}
