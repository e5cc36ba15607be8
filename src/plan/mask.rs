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
        let (r, rw) = (radius as usize, w.div_ceil(64));
        // Rows unpacked to whole words (a row straddles words in the packed
        // layout), each dilated along x with word shifts, then each output
        // row the OR of its window of rows: the live obstacle test dilates
        // several masks per frame pair, and cell by cell that cost more
        // than the rest of it together.
        let mut rows = vec![0u64; h * rw];
        let mut spread = vec![0u64; rw];
        for (y, row) in rows.chunks_exact_mut(rw).enumerate() {
            for (k, word) in row.iter_mut().enumerate() {
                let n = (w - 64 * k).min(64);
                *word = bits_at(&self.words, y * w + 64 * k, n);
            }
            dilate_row(row, r, w, &mut spread);
        }
        let mut words = vec![0u64; self.words.len()];
        let mut out = vec![0u64; rw];
        for y in 0..h {
            out.fill(0);
            for src in rows[y.saturating_sub(r) * rw..(y + r + 1).min(h) * rw].chunks_exact(rw) {
                for (o, s) in out.iter_mut().zip(src) {
                    *o |= s;
                }
            }
            for (k, &word) in out.iter().enumerate() {
                or_bits(&mut words, y * w + 64 * k, word);
            }
        }
        PackedMask {
            width: self.width,
            height: self.height,
            words,
        }
    }
}

/// Bits `start..start + n` (`n` ≤ 64, within `words`) of a packed stream, the first lowest.
fn bits_at(words: &[u64], start: usize, n: usize) -> u64 {
    let (i, s) = (start / 64, start % 64);
    let mut v = words[i] >> s;
    if s != 0 && s + n > 64 {
        v |= words[i + 1] << (64 - s);
    }
    if n < 64 { v & ((1 << n) - 1) } else { v }
}

/// ORs `v` into the packed stream from bit `start` on; `v` has no bits past the stream's end.
fn or_bits(words: &mut [u64], start: usize, v: u64) {
    let (i, s) = (start / 64, start % 64);
    words[i] |= v << s;
    if s != 0 && v >> (64 - s) != 0 {
        words[i + 1] |= v >> (64 - s);
    }
}

/// Dilates one row of `w` cells (bit x of word x / 64) by `r` along x, in
/// place; `tmp` is scratch of the row's length. Spreading by 0..=d toward
/// both sides, d doubling, takes log2(r) shifts rather than r.
fn dilate_row(row: &mut [u64], r: usize, w: usize, tmp: &mut [u64]) {
    let mut reach = 0;
    while reach < r {
        let step = (reach + 1).min(r - reach);
        tmp.copy_from_slice(row);
        shift_or(row, tmp, step);
        reach += step;
    }
    if !w.is_multiple_of(64) {
        let last = row.len() - 1;
        row[last] &= (1 << (w % 64)) - 1;
    }
}

/// `row |= src << s | src >> s` across words (`s` < 64·len; bits past the row's end are cleared by the caller).
fn shift_or(row: &mut [u64], src: &[u64], s: usize) {
    let (q, b) = ((s / 64) as isize, (s % 64) as u32);
    let n = src.len();
    let at = |i: isize| {
        if (0..n as isize).contains(&i) {
            src[i as usize]
        } else {
            0
        }
    };
    for (k, word) in row.iter_mut().enumerate() {
        let k = k as isize;
        // Toward higher x: bit x of src lands on x + s.
        let up = if b == 0 {
            at(k - q)
        } else {
            at(k - q) << b | at(k - q - 1) >> (64 - b)
        };
        // Toward lower x.
        let down = if b == 0 {
            at(k + q)
        } else {
            at(k + q) >> b | at(k + q + 1) << (64 - b)
        };
        *word |= up | down;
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

    #[test]
    fn dilation_is_every_cell_within_the_radius_of_a_set_cell() {
        // Widths below, at and across word boundaries, radii beyond a word.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for (w, h) in [(220, 165), (1, 7), (63, 5), (64, 9), (65, 4), (130, 3)] {
            for r in [1, 2, 3, 7, 31, 64, 70] {
                let m = PackedMask::from_fn(w, h, |_, _| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    seed.is_multiple_of(97)
                })
                .unwrap();
                let d = m.dilate(r);
                for y in 0..h {
                    for x in 0..w {
                        let near = (y.saturating_sub(r)..(y + r + 1).min(h)).any(|yy| {
                            (x.saturating_sub(r)..(x + r + 1).min(w)).any(|xx| m.get(xx, yy))
                        });
                        assert_eq!(d.get(x, y), near, "{w}x{h} r {r} at ({x}, {y})");
                    }
                }
                assert!(PackedMask::from_words(w, h, d.words().to_vec()).is_ok());
            }
        }
    }
}
