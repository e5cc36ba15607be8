//! The shadow test: a pixel that no background sample matches may still be
//! the background, darker. In a cast shadow a surface keeps its colour and
//! loses light, so the pixel is the background value scaled by a ratio α
//! below 1 with little change of chromaticity (Horprasert, Harwood and
//! Davis 1999; Cucchiara et al. 2003). An arm passing in front differs in
//! hue or is brighter; a covered lens is darker than any shadow.

use crate::config::ShadowConfig;

/// L1 colour distortion that sensor noise alone reaches in a dark pixel
/// (three channels of a few grey levels each), allowed on top of the
/// configured relative one so that deep shadows are not lost to noise.
const NOISE_FLOOR: f32 = 9.0;

/// Brightest sum of three channels.
const MAX_SUM: usize = 3 * u8::MAX as usize;

/// The configured band and tolerance, ready for per-pixel use.
#[derive(Debug, Clone)]
pub struct ShadowTest {
    min_ratio: f32,
    max_ratio: f32,
    max_chroma: f32,
    /// Per Σx, the range of Σb whose band test holds, as `[lo, hi]`
    /// (empty: lo > hi).
    band: Box<[[u16; 2]; MAX_SUM + 1]>,
}

impl ShadowTest {
    pub fn new(cfg: &ShadowConfig) -> Self {
        let mut test = Self {
            min_ratio: cfg.min_ratio as f32,
            max_ratio: cfg.max_ratio as f32,
            max_chroma: cfg.max_chroma as f32,
            band: Box::new([[1, 0]; MAX_SUM + 1]),
        };
        // Each side of the band is monotonic in Σb (a product with a
        // positive constant never decreases), so the Σb that pass form one
        // interval: found by the test's own arithmetic, it is exact.
        for sx in 0..=MAX_SUM {
            let mut pass = (0..=MAX_SUM as u16).filter(|&sb| test.in_band(sx as f32, sb as f32));
            if let Some(lo) = pass.next() {
                test.band[sx] = [lo, pass.next_back().unwrap_or(lo)];
            }
        }
        test
    }

    /// The ratio part of [`explains`](Self::explains) on the channel sums.
    #[inline(always)]
    fn in_band(&self, sx: f32, sb: f32) -> bool {
        (sx < sb * self.max_ratio) & (sx >= sb * self.min_ratio)
    }

    /// For a pixel of brightness `sx` (its channels' sum), the range of
    /// background brightness Σb, inclusive, whose ratio to it lies in the
    /// band: a sample outside it cannot explain the pixel, and an integer
    /// comparison says so at a fraction of the full test's cost.
    #[inline(always)]
    pub fn band_range(&self, sx: u16) -> [u16; 2] {
        self.band[(sx as usize).min(MAX_SUM)]
    }

    /// Whether colour `x` is background colour `b` in shadow: the
    /// brightness ratio α = Σx / Σb lies in the band and, with b scaled to
    /// x's brightness, the remaining difference |x - αb|₁ is at most
    /// `max_chroma` of Σx (plus the noise floor).
    #[inline]
    pub fn explains(&self, x: [u8; 3], b: [u8; 3]) -> bool {
        self.explains_f32(x.map(f32::from), b.map(f32::from))
    }

    /// [`explains`](Self::explains) on channel values already in `f32`
    /// (exact, as they are whole numbers), without branches, so that a
    /// loop over pixels vectorises.
    #[inline(always)]
    pub fn explains_f32(&self, x: [f32; 3], b: [f32; 3]) -> bool {
        let sx = x[0] + x[1] + x[2];
        let sb = b[0] + b[1] + b[2];
        let in_band = self.in_band(sx, sb);
        // |x - αb|₁ ≤ tolerance with α = Σx/Σb, multiplied through by Σb
        // (positive wherever the band holds): no division, the slowest
        // vector step, and the left side is whole numbers below 2^24, so
        // exact.
        let d = |c: usize| (x[c] * sb - sx * b[c]).abs();
        let distortion = d(0) + d(1) + d(2);
        in_band & (distortion <= (self.max_chroma * sx + NOISE_FLOOR) * sb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test() -> ShadowTest {
        ShadowTest::new(&ShadowConfig::default())
    }

    #[test]
    fn darker_by_a_ratio_in_the_band_with_the_same_colour_is_shadow() {
        let b = [200, 120, 40];
        for ratio in [0.45f32, 0.6, 0.8, 0.9] {
            let x = b.map(|v| (v as f32 * ratio).round() as u8);
            assert!(test().explains(x, b), "ratio {ratio}");
        }
        // Noise of a few levels per channel in a deep shadow.
        assert!(test().explains([92, 52, 21], b));
    }

    #[test]
    fn the_band_range_is_exactly_where_the_ratio_test_holds() {
        for cfg in [
            ShadowConfig::default(),
            ShadowConfig {
                min_ratio: 0.0,
                max_ratio: 1.0,
                ..ShadowConfig::default()
            },
        ] {
            let t = ShadowTest::new(&cfg);
            for sx in 0..=MAX_SUM as u16 {
                let [lo, hi] = t.band_range(sx);
                for sb in 0..=MAX_SUM as u16 {
                    assert_eq!(
                        (lo..=hi).contains(&sb),
                        t.in_band(sx as f32, sb as f32),
                        "Σx {sx}, Σb {sb}, range {lo}..={hi}"
                    );
                }
            }
        }
    }

    #[test]
    fn brighter_too_dark_or_another_colour_is_not() {
        let b = [200, 120, 40];
        assert!(!test().explains(b, b), "no darker: no shadow");
        assert!(!test().explains([60, 36, 12], b), "darker than any shadow");
        // As dark as a 60 % shadow, but neutral grey: an object.
        assert!(!test().explains([72, 72, 72], b));
        // The same brightness, shifted towards blue.
        assert!(!test().explains([90, 70, 56], b));
        assert!(!test().explains([0, 0, 0], [0, 0, 0]));
    }
}
