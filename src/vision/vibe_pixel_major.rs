//! EXPERIMENT (measured, then removed): ViBe with a pixel-major model (the
//! N samples of a pixel contiguous) and the classic per-pixel early exit,
//! to compare against the sample-plane layout of `vibe.rs`. Same updates.

use rand::RngCore;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::GrayImage;

use super::VisionError;
use super::subtractor::{Subtractor, check_size};
use crate::config::VibeConfig;

const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

pub struct VibePixelMajor {
    width: usize,
    height: usize,
    model: Vec<u8>,
    samples: usize,
    max_distance: u8,
    min_matches: u8,
    gaps: Vec<u16>,
    rng: Xoshiro256PlusPlus,
}

impl VibePixelMajor {
    pub fn new(params: &VibeConfig, init: &GrayImage, mut rng: Xoshiro256PlusPlus) -> Self {
        let (w, h) = (init.width() as usize, init.height() as usize);
        let n = params.samples as usize;
        let mut model = vec![0u8; w * h * n];
        let f = init.pixels();
        for y in 0..h {
            for x in 0..w {
                for k in 0..n {
                    let (dx, dy) = NEIGHBOURS[(rng.next_u64() & 7) as usize];
                    let nx = x.saturating_add_signed(dx).min(w - 1);
                    let ny = y.saturating_add_signed(dy).min(h - 1);
                    model[(y * w + x) * n + k] = f[ny * w + nx];
                }
            }
        }
        let log_q = (1.0 - 1.0 / params.subsampling as f64).ln();
        let gaps = (0..1usize << 16)
            .map(|i| {
                (1.0 + (((i as f64 + 0.5) / 65536.0).ln() / log_q).floor()).min(65535.0) as u16
            })
            .collect();
        Self {
            width: w,
            height: h,
            model,
            samples: n,
            max_distance: (params.radius - 1) as u8,
            min_matches: params.min_matches as u8,
            gaps,
            rng,
        }
    }
}

impl Subtractor for VibePixelMajor {
    fn apply(&mut self, frame: &GrayImage, mask: &mut GrayImage) -> Result<(), VisionError> {
        let (w, h) = (self.width, self.height);
        check_size("frame", frame, w as u32, h as u32)?;
        let (f, m) = (frame.pixels(), mask.pixels_mut());
        let n = self.samples;
        for (p, (&x, o)) in f.iter().zip(m.iter_mut()).enumerate() {
            let s = &self.model[p * n..p * n + n];
            let mut count = 0;
            let mut bg = false;
            for &v in s {
                if x.abs_diff(v) <= self.max_distance {
                    count += 1;
                    if count >= self.min_matches {
                        bg = true;
                        break;
                    }
                }
            }
            *o = if bg { 0 } else { 255 };
        }
        let npix = f.len();
        for neighbour in [false, true] {
            let (mut pos, mut x, mut y) = (0usize, 0usize, 0usize);
            loop {
                let bits = self.rng.next_u64();
                let skip = self.gaps[(bits & 0xFFFF) as usize] as usize - 1;
                pos += skip;
                x += skip;
                while x >= w {
                    x -= w;
                    y += 1;
                }
                if pos >= npix {
                    break;
                }
                if m[pos] == 0 {
                    let k = (((bits >> 16) & 0xFFFF_FFFF) * n as u64 >> 32) as usize;
                    let target = if neighbour {
                        let (dx, dy) = NEIGHBOURS[(bits >> 48) as usize & 7];
                        y.saturating_add_signed(dy).min(h - 1) * w
                            + x.saturating_add_signed(dx).min(w - 1)
                    } else {
                        pos
                    };
                    self.model[target * n + k] = f[pos];
                }
                pos += 1;
                x += 1;
                if x == w {
                    x = 0;
                    y += 1;
                }
            }
        }
        Ok(())
    }
}
