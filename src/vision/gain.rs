//! Global gain compensation per camera. A light switched on, a cloud, an
//! auto-exposure step: the whole frame brightens or darkens at once, and
//! every pixel leaves its background model's radius together. The gain is
//! the median, over pixels that were background in the previous frame, of
//! the frame's brightness over the model's; the frame is divided by it
//! before subtraction. The median ignores the arm and the few pixels the
//! light changed differently; the model keeps learning from compensated
//! frames, so the gain stays relative to what it has seen.

use visroad_camera::GrayImage;

use super::planes::Planes;
use super::subtractor::Subtractor;
use crate::config::GainConfig;

/// Along a sampled row every STEP-th pixel is sampled (a prime, so the
/// samples do not line up with texture periods), from an offset that moves
/// by ROW_SHIFT from one sampled row to the next; rows are left out so that
/// about SAMPLES remain (every 4th row of a 640x480 frame, all rows of a
/// small one). The estimate's cost is memory traffic (a sample reads the
/// frame's and the model's planes and the last mask): a sample every 13
/// pixels of every row read every cache line of them, while a row left out
/// is lines never read.
const STEP: usize = 13;
const ROW_SHIFT: usize = 5;
const SAMPLES: usize = 5000;
/// Ratio histogram: BINS bins of 1/RESOLUTION over [0, BINS/RESOLUTION).
const RESOLUTION: f32 = 256.0;
const BINS: usize = 1024;
/// Fewer usable samples than this and the frame is left as it is.
const MIN_SAMPLES: u32 = 500;
/// References darker than this (sum over channels per channel) say little
/// about a ratio; brighter frame values may be clipped.
const DARK: u32 = 12;
const BRIGHT: u32 = 250;

/// One camera's compensation state.
pub struct GainCompensator {
    cfg: GainConfig,
    hist: Vec<u32>,
    /// The sampled pixels of a `size` frame, and their references.
    pixels: Vec<u32>,
    size: (u32, u32),
    references: Vec<u32>,
    last: f32,
}

impl GainCompensator {
    pub fn new(cfg: &GainConfig) -> Self {
        Self {
            cfg: *cfg,
            hist: vec![0; BINS],
            pixels: Vec::new(),
            size: (0, 0),
            references: Vec::new(),
            last: 1.0,
        }
    }

    /// The gain applied to the last frame (1: none).
    pub fn last(&self) -> f32 {
        self.last
    }

    /// Estimates `frame`'s gain against `model` and divides the frame by
    /// it. `previous` is the last raw classification (0 = background), or
    /// `None` before the first.
    pub fn compensate(
        &mut self,
        frame: &mut Planes,
        previous: Option<&GrayImage>,
        model: &dyn Subtractor,
    ) {
        self.last = 1.0;
        if !self.cfg.enabled {
            return;
        }
        let g = self.estimate(frame, previous, model);
        if (g - 1.0).abs() > self.cfg.deadband as f32 {
            divide(frame, g);
            self.last = g;
        }
    }

    fn estimate(
        &mut self,
        frame: &Planes,
        previous: Option<&GrayImage>,
        model: &dyn Subtractor,
    ) -> f32 {
        self.hist.fill(0);
        let ch = frame.channels() as u32;
        let mut used = 0u32;
        let size = (frame.width(), frame.height());
        if self.size != size {
            self.pixels = sampled_pixels(size.0 as usize, size.1 as usize);
            self.size = size;
        }
        model.references(&self.pixels, &mut self.references);
        for (&i, &b) in self.pixels.iter().zip(&self.references) {
            let i = i as usize;
            if previous.is_some_and(|m| m.pixels()[i] != 0) {
                continue;
            }
            let x = frame.sum_at(i);
            if b < DARK * ch || x > BRIGHT * ch {
                continue;
            }
            let bin = (x as f32 / b as f32 * RESOLUTION) as usize;
            self.hist[bin.min(BINS - 1)] += 1;
            used += 1;
        }
        if used < MIN_SAMPLES {
            return 1.0;
        }
        let mut seen = 0;
        for (bin, &n) in self.hist.iter().enumerate() {
            seen += n;
            if 2 * seen >= used {
                return ((bin as f32 + 0.5) / RESOLUTION).clamp(0.25, 3.99);
            }
        }
        1.0
    }
}

/// The pixels the estimate samples in a `width × height` frame, increasing.
fn sampled_pixels(width: usize, height: usize) -> Vec<u32> {
    let row_step = (width * height / STEP / SAMPLES).max(1);
    (0..height)
        .step_by(row_step)
        .enumerate()
        .flat_map(|(k, y)| {
            (k * ROW_SHIFT % STEP..width)
                .step_by(STEP)
                .map(move |x| (y * width + x) as u32)
        })
        .collect()
}

/// Every byte divided by `gain`, rounded, clipped to 255 (fixed point, so
/// the loop vectorises; compiled a second time for AVX2, twice the lanes,
/// and chosen at run time where the CPU has it).
fn divide(frame: &mut Planes, gain: f32) {
    let k = (256.0 / gain).round() as u32;
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { divide_avx2(frame.data_mut(), k) };
        return;
    }
    divide_any(frame.data_mut(), k);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn divide_avx2(data: &mut [u8], k: u32) {
    divide_any(data, k);
}

#[inline(always)]
fn divide_any(data: &mut [u8], k: u32) {
    for v in data {
        *v = ((*v as u32 * k + 128) >> 8).min(255) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ShadowConfig;
    use crate::vision::gaussian::RunningGaussian;

    fn textured(w: u32, h: u32, scale: f32) -> Planes {
        let mut p = Planes::new(w, h, 3);
        let n = (w * h) as usize;
        for i in 0..n {
            for c in 0..3 {
                let base = 40.0 + ((i * 31 + c * 17) % 150) as f32;
                p.data_mut()[c * n + i] = (base * scale).round().min(255.0) as u8;
            }
        }
        p
    }

    fn model(bg: &Planes) -> RunningGaussian {
        let params = crate::config::Config::embedded().unwrap().vision.gaussian;
        RunningGaussian::new(&params, &ShadowConfig::default(), bg)
    }

    #[test]
    fn samples_spread_over_the_frame_and_skip_rows_only_where_there_are_plenty() {
        let big = sampled_pixels(640, 480);
        assert!(big.windows(2).all(|p| p[0] < p[1]) && *big.last().unwrap() < 640 * 480);
        assert!((5000..7000).contains(&big.len()), "{} samples", big.len());
        assert!(big.iter().all(|&i| (i / 640) % 4 == 0));
        // Every column residue is sampled somewhere, not one texture phase.
        let phases: std::collections::HashSet<u32> = big.iter().map(|&i| i % 640 % 13).collect();
        assert_eq!(phases.len(), 13);
        let small = sampled_pixels(160, 120);
        assert!(small.len() > 1400 && small.iter().any(|&i| i / 160 == 1));
    }

    #[test]
    fn a_brighter_frame_is_brought_back_to_the_model() {
        let bg = textured(160, 120, 1.0);
        let g = model(&bg);
        let mut comp = GainCompensator::new(&GainConfig::default());
        let mut frame = textured(160, 120, 1.3);
        comp.compensate(&mut frame, None, &g);
        assert!((comp.last() - 1.3).abs() < 0.01, "gain {}", comp.last());
        let worst = frame
            .data()
            .iter()
            .zip(bg.data())
            .map(|(&a, &b)| a.abs_diff(b))
            .max()
            .unwrap();
        assert!(worst <= 2, "off by {worst} after compensation");
    }

    #[test]
    fn the_arm_of_the_previous_frame_and_small_changes_are_ignored() {
        let bg = textured(160, 120, 1.0);
        let g = model(&bg);
        let mut comp = GainCompensator::new(&GainConfig::default());
        // 40 % of the frame much brighter (the arm), marked in the last mask.
        let mut frame = textured(160, 120, 1.0);
        let mut previous = GrayImage::new(160, 120);
        let n = frame.len();
        for i in 0..n * 2 / 5 {
            previous.pixels_mut()[i] = 255;
            for c in 0..3 {
                frame.data_mut()[c * n + i] = 250;
            }
        }
        let before = frame.clone();
        comp.compensate(&mut frame, Some(&previous), &g);
        assert_eq!(comp.last(), 1.0);
        assert_eq!(frame, before);
        // Within the deadband nothing is touched either.
        let mut slight = textured(160, 120, 1.01);
        let copy = slight.clone();
        comp.compensate(&mut slight, None, &g);
        assert_eq!(slight, copy);
    }
}
