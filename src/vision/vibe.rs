//! ViBe background subtraction, implemented from the paper: O. Barnich and
//! M. Van Droogenbroeck, "ViBe: A Universal Background Subtraction Algorithm
//! for Video Sequences", IEEE Trans. Image Processing 20(6), 2011.
//!
//! ViBe is covered by patents (US 8009918 B2, EP 2015252); see the README.
//! [`super::gaussian`] is the unencumbered alternative.
//!
//! Each pixel keeps N samples of past values. A pixel is background when at
//! least #min samples lie closer than R to its value. A background pixel
//! replaces a random one of its own samples with probability 1/φ, and,
//! independently, a random sample of a random 8-neighbour with probability
//! 1/φ. The model starts from one frame: every sample is the value of a
//! random 8-neighbour.
//!
//! Layout, for the cache: the model is N sample planes, each one image of
//! bytes. A block of 64 pixels is compared plane by plane and stops as soon
//! as every pixel of the block has #min matches, which for background blocks
//! happens after #min planes. So a frame reads about #min planes plus all N
//! only where the arm is, instead of the whole 6 MB model that a
//! pixel-major layout (N bytes per pixel) must touch. Segmentation runs over
//! the whole frame first, then the updates, as the authors' own library
//! splits them; the update pass draws geometric gaps between events rather
//! than a random number per pixel.

use rand::RngCore;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::GrayImage;

use super::VisionError;
use super::subtractor::{Subtractor, check_size};
use crate::config::VibeConfig;

/// Pixels compared together; planes are padded to a whole number of blocks.
const BLOCK: usize = 64;

/// Offsets (dx, dy) of the 8-neighbourhood.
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

/// Resolution of the geometric gap table (16 random bits per draw).
const GAP_TABLE_BITS: u32 = 16;

/// Update events whose targets are prefetched before they are written.
const UPDATE_BATCH: usize = 16;

pub struct Vibe {
    width: usize,
    height: usize,
    /// Length of each sample plane: pixels rounded up to whole blocks.
    stride: usize,
    /// `samples` planes of `stride` bytes; plane k holds every pixel's k-th sample.
    model: Vec<u8>,
    samples: usize,
    /// A sample matches when |x - s| <= this (R - 1, so R = 256 fits a byte).
    max_distance: u8,
    min_matches: u8,
    propagation: bool,
    /// Gaps between update events, indexed by 16 random bits: the inverse
    /// CDF of the geometric distribution with p = 1/φ at bin centres.
    gaps: Vec<u16>,
    rng: Xoshiro256PlusPlus,
}

impl Vibe {
    /// A model of `init`'s size filled by neighbourhood sampling of `init`.
    /// `params` must be valid (the config checks them).
    pub fn new(params: &VibeConfig, init: &GrayImage, rng: Xoshiro256PlusPlus) -> Self {
        let (width, height) = (init.width() as usize, init.height() as usize);
        let stride = (width * height).div_ceil(BLOCK) * BLOCK;
        let samples = params.samples as usize;
        let mut vibe = Self {
            width,
            height,
            stride,
            model: vec![0; samples * stride],
            samples,
            max_distance: (params.radius - 1) as u8,
            min_matches: params.min_matches as u8,
            propagation: params.propagation,
            gaps: gap_table(params.subsampling),
            rng,
        };
        vibe.fill_from(init.pixels());
        vibe
    }

    /// Sets every sample to the value of a random 8-neighbour in `frame`
    /// (edges replicated, so border pixels sample from the image only).
    fn fill_from(&mut self, frame: &[u8]) {
        let (w, h) = (self.width, self.height);
        let pw = w + 2;
        let mut padded = vec![0u8; pw * (h + 2)];
        for y in 0..h + 2 {
            let src = y.clamp(1, h) - 1;
            let row = &frame[src * w..(src + 1) * w];
            let dst = &mut padded[y * pw..(y + 1) * pw];
            dst[1..=w].copy_from_slice(row);
            dst[0] = row[0];
            dst[w + 1] = row[w - 1];
        }
        let offsets = NEIGHBOURS.map(|(dx, dy)| dy * pw as isize + dx);
        let (mut bits, mut left) = (0u64, 0u32);
        for plane in self.model.chunks_exact_mut(self.stride) {
            for (y, row) in plane[..w * h].chunks_exact_mut(w).enumerate() {
                let centre = (y + 1) * pw + 1;
                for (x, s) in row.iter_mut().enumerate() {
                    if left == 0 {
                        bits = self.rng.next_u64();
                        left = 21;
                    }
                    let off = offsets[(bits & 7) as usize];
                    bits >>= 3;
                    left -= 1;
                    *s = padded[(centre + x).wrapping_add_signed(off)];
                }
            }
        }
    }

    /// Foreground (255) where fewer than #min samples match, else 0.
    fn segment(&self, frame: &[u8], mask: &mut [u8]) {
        let full = frame.len() / BLOCK * BLOCK;
        for (b, (f, m)) in frame[..full]
            .chunks_exact(BLOCK)
            .zip(mask[..full].chunks_exact_mut(BLOCK))
            .enumerate()
        {
            let f: &[u8; BLOCK] = f.try_into().expect("exact chunk");
            let m: &mut [u8; BLOCK] = m.try_into().expect("exact chunk");
            self.segment_block(b * BLOCK, f, m);
        }
        if full < frame.len() {
            // The padding behind the last pixels holds zeros in every plane.
            let tail = frame.len() - full;
            let mut f = [0u8; BLOCK];
            let mut m = [0u8; BLOCK];
            f[..tail].copy_from_slice(&frame[full..]);
            self.segment_block(full, &f, &mut m);
            mask[full..].copy_from_slice(&m[..tail]);
        }
    }

    #[inline(always)]
    fn segment_block(&self, start: usize, f: &[u8; BLOCK], m: &mut [u8; BLOCK]) {
        let mut count = [0u8; BLOCK];
        let (r, min) = (self.max_distance, self.min_matches);
        for k in 0..self.samples {
            let plane: &[u8; BLOCK] = self.model[k * self.stride + start..][..BLOCK]
                .try_into()
                .expect("block inside the plane");
            for p in 0..BLOCK {
                count[p] += (f[p].abs_diff(plane[p]) <= r) as u8;
            }
            // Branch-free minimum over the block, then one predictable branch.
            if k + 1 >= min as usize && count.iter().fold(u8::MAX, |a, &c| a.min(c)) >= min {
                break;
            }
        }
        for p in 0..BLOCK {
            m[p] = if count[p] >= min { 0 } else { 255 };
        }
    }

    /// The conservative update from the raw segmentation: each background
    /// pixel replaces one of its own samples (prob. 1/φ) and, independently,
    /// one sample of a random 8-neighbour (prob. 1/φ) with its value,
    /// unless propagation is off.
    fn update(&mut self, frame: &[u8], mask: &[u8]) {
        self.update_pass::<false>(frame, mask);
        if self.propagation {
            self.update_pass::<true>(frame, mask);
        }
    }

    /// One stream of update events, into the pixel's own model or into a
    /// neighbour's. The writes land on random planes, mostly outside the
    /// cache, so targets are found a batch ahead and prefetched, and a
    /// batch is written while the next one's lines are on their way.
    /// Writes still happen in event order: the result is the sequential one.
    fn update_pass<const NEIGHBOUR: bool>(&mut self, frame: &[u8], mask: &[u8]) {
        let (n, w, h) = (frame.len(), self.width, self.height);
        let (mut pos, mut x, mut y) = (0usize, 0usize, 0usize);
        let mut ready = [(0usize, 0u8); UPDATE_BATCH];
        let mut ready_len = 0;
        let mut next = [(0usize, 0u8); UPDATE_BATCH];
        loop {
            let mut next_len = 0;
            while next_len < UPDATE_BATCH {
                let bits = self.rng.next_u64();
                let skip = self.gap(bits) - 1;
                pos += skip;
                if NEIGHBOUR {
                    x += skip;
                    while x >= w {
                        x -= w;
                        y += 1;
                    }
                }
                if pos >= n {
                    break;
                }
                if mask[pos] == 0 {
                    let target = if NEIGHBOUR {
                        let (dx, dy) = NEIGHBOURS[(bits >> 48) as usize & 7];
                        // Off-image neighbours clamp to the nearest edge pixel.
                        let nx = x.saturating_add_signed(dx).min(w - 1);
                        let ny = y.saturating_add_signed(dy).min(h - 1);
                        ny * w + nx
                    } else {
                        pos
                    };
                    let at = self.sample_index(bits) * self.stride + target;
                    prefetch(&self.model[at]);
                    next[next_len] = (at, frame[pos]);
                    next_len += 1;
                }
                pos += 1;
                if NEIGHBOUR {
                    x += 1;
                    if x == w {
                        x = 0;
                        y += 1;
                    }
                }
            }
            for &(at, v) in &ready[..ready_len] {
                self.model[at] = v;
            }
            ready = next;
            ready_len = next_len;
            if pos >= n {
                break;
            }
        }
        for &(at, v) in &ready[..ready_len] {
            self.model[at] = v;
        }
    }

    /// Pixels from this event to the next (at least 1), from the low 16 bits.
    #[inline(always)]
    fn gap(&self, bits: u64) -> usize {
        self.gaps[(bits & ((1 << GAP_TABLE_BITS) - 1)) as usize] as usize
    }

    /// A uniform sample index from bits 16..48 (multiply-shift, bias < N/2^32).
    #[inline(always)]
    fn sample_index(&self, bits: u64) -> usize {
        ((((bits >> 16) & 0xFFFF_FFFF) * self.samples as u64) >> 32) as usize
    }
}

impl Subtractor for Vibe {
    fn classify(&mut self, frame: &GrayImage, mask: &mut GrayImage) -> Result<(), VisionError> {
        let (w, h) = (self.width as u32, self.height as u32);
        check_size("frame", frame, w, h)?;
        check_size("mask buffer", mask, w, h)?;
        self.segment(frame.pixels(), mask.pixels_mut());
        Ok(())
    }

    fn learn(&mut self, frame: &GrayImage, mask: &GrayImage) -> Result<(), VisionError> {
        let (w, h) = (self.width as u32, self.height as u32);
        check_size("frame", frame, w, h)?;
        check_size("mask", mask, w, h)?;
        self.update(frame.pixels(), mask.pixels());
        Ok(())
    }
}

/// Asks for the cache line holding `byte` ahead of a write to it.
#[inline(always)]
fn prefetch(byte: &u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86_64 baseline, and a prefetch only hints
    // the cache: it never faults and has no effect on memory contents.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(byte as *const u8 as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = byte;
}

/// Inverse CDF of the geometric distribution on {1, 2, ...} with p = 1/φ,
/// at the centres of 2^16 equal-probability bins.
fn gap_table(subsampling: u32) -> Vec<u16> {
    let bins = 1usize << GAP_TABLE_BITS;
    if subsampling <= 1 {
        return vec![1; bins];
    }
    let log_q = (1.0 - 1.0 / subsampling as f64).ln();
    (0..bins)
        .map(|i| {
            let u = (i as f64 + 0.5) / bins as f64;
            // P(G > g) = q^g, so G = 1 + floor(ln u / ln q) for u uniform.
            (1.0 + (u.ln() / log_q).floor()).min(u16::MAX as f64) as u16
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn params() -> VibeConfig {
        VibeConfig {
            samples: 20,
            radius: 20,
            min_matches: 2,
            subsampling: 16,
            propagation: true,
        }
    }

    fn textured(w: u32, h: u32, seed: u64) -> GrayImage {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let base = if (x / 8 + y / 8) % 2 == 0 { 60 } else { 180 };
                (base + (rng.next_u32() % 7) as i32 - 3) as u8
            })
            .collect();
        GrayImage::from_vec(w, h, px).unwrap()
    }

    /// The definition, pixel by pixel, over all samples.
    fn reference_segment(v: &Vibe, frame: &[u8]) -> Vec<u8> {
        (0..frame.len())
            .map(|p| {
                let matches = (0..v.samples)
                    .filter(|&k| {
                        (frame[p] as i32 - v.model[k * v.stride + p] as i32).abs()
                            < v.max_distance as i32 + 1
                    })
                    .count();
                if matches >= v.min_matches as usize {
                    0
                } else {
                    255
                }
            })
            .collect()
    }

    #[test]
    fn blocked_segmentation_equals_the_definition() {
        // 37x23 is not a multiple of the block, so the tail path runs too.
        let bg = textured(37, 23, 1);
        let mut v = Vibe::new(&params(), &bg, Xoshiro256PlusPlus::seed_from_u64(5));
        let mut frame = textured(37, 23, 2);
        for (i, p) in frame.pixels_mut().iter_mut().enumerate() {
            if i % 37 > 10 && i % 37 < 20 {
                *p = p.wrapping_add((i % 50) as u8);
            }
        }
        for _ in 0..20 {
            let mut mask = GrayImage::new(37, 23);
            let expected = reference_segment(&v, frame.pixels());
            v.apply(&frame, &mut mask).unwrap();
            assert_eq!(mask.pixels(), &expected[..]);
        }
    }

    #[test]
    fn min_matches_and_radius_are_the_papers() {
        let bg = GrayImage::from_vec(64, 1, vec![100; 64]).unwrap();
        let mut v = Vibe::new(&params(), &bg, Xoshiro256PlusPlus::seed_from_u64(1));
        // Pixel 0: exactly one sample within R; pixel 1: exactly two.
        for k in 0..20 {
            v.model[k * v.stride] = if k == 7 { 119 } else { 0 };
            v.model[k * v.stride + 1] = if k == 3 || k == 15 { 81 } else { 0 };
            v.model[k * v.stride + 2] = if k < 2 { 120 } else { 0 };
        }
        let mut mask = GrayImage::new(64, 1);
        v.segment(bg.pixels(), mask.pixels_mut());
        // |100 - 120| = 20 is not < R.
        assert_eq!(&mask.pixels()[..4], &[255, 0, 255, 0]);
    }

    #[test]
    fn a_static_scene_stays_background_and_an_intruder_is_found() {
        let bg = textured(96, 64, 3);
        let mut v = Vibe::new(&params(), &bg, Xoshiro256PlusPlus::seed_from_u64(9));
        let mut mask = GrayImage::new(96, 64);
        for s in 10..20 {
            v.apply(&textured(96, 64, s), &mut mask).unwrap();
            assert_eq!(mask.nonzero_fraction(), 0.0, "frame {s}");
        }
        let mut frame = textured(96, 64, 30);
        for y in 20..40 {
            for x in 30..60 {
                frame.pixels_mut()[y * 96 + x] = 255;
            }
        }
        v.apply(&frame, &mut mask).unwrap();
        let fg: Vec<usize> = (0..96 * 64).filter(|&i| mask.pixels()[i] == 255).collect();
        assert!(
            fg.iter()
                .all(|&i| (20..40).contains(&(i / 96)) && (30..60).contains(&(i % 96)))
        );
        // The bright square differs by >= 75 from both checker greys.
        assert_eq!(fg.len(), 20 * 30);
    }

    #[test]
    fn updates_replace_about_one_sample_in_phi_per_background_pixel() {
        let bg = GrayImage::from_vec(200, 100, vec![50; 20_000]).unwrap();
        let mut v = Vibe::new(&params(), &bg, Xoshiro256PlusPlus::seed_from_u64(2));
        let frame = GrayImage::from_vec(200, 100, vec![60; 20_000]).unwrap();
        let mut mask = GrayImage::new(200, 100);
        v.apply(&frame, &mut mask).unwrap();
        let changed = v.model.iter().filter(|&&s| s == 60).count() as f64;
        // Two independent events per pixel at 1/16 each (a few coincide).
        let expected = 2.0 * 20_000.0 / 16.0;
        assert!(
            (changed - expected).abs() < 0.06 * expected,
            "{changed} vs {expected}"
        );
        // Without propagation only the pixel's own event remains.
        let no_prop = VibeConfig {
            propagation: false,
            ..params()
        };
        let mut v = Vibe::new(&no_prop, &bg, Xoshiro256PlusPlus::seed_from_u64(2));
        v.apply(&frame, &mut mask).unwrap();
        let changed = v.model.iter().filter(|&&s| s == 60).count() as f64;
        let expected = 20_000.0 / 16.0;
        assert!(
            (changed - expected).abs() < 0.08 * expected,
            "{changed} vs {expected}"
        );
        // The first frame's samples come from the frame itself.
        let fresh = Vibe::new(&params(), &frame, Xoshiro256PlusPlus::seed_from_u64(2));
        assert!(fresh.model[..20_000].iter().all(|&s| s == 60));
    }

    #[test]
    fn gap_table_is_geometric() {
        let t = gap_table(16);
        let mean = t.iter().map(|&g| g as f64).sum::<f64>() / t.len() as f64;
        assert!((mean - 16.0).abs() < 0.05, "mean gap {mean}");
        let ones = t.iter().filter(|&&g| g == 1).count() as f64 / t.len() as f64;
        assert!((ones - 1.0 / 16.0).abs() < 1e-4, "P(gap = 1) = {ones}");
        assert!(gap_table(1).iter().all(|&g| g == 1));
    }

    #[test]
    fn wrong_sizes_are_errors() {
        let bg = textured(32, 16, 1);
        let mut v = Vibe::new(&params(), &bg, Xoshiro256PlusPlus::seed_from_u64(1));
        let err = v
            .apply(&textured(16, 32, 1), &mut GrayImage::new(32, 16))
            .unwrap_err();
        assert!(err.to_string().contains("expected 32x16"), "{err}");
    }
}
