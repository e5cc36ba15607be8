//! ViBe background subtraction, implemented from the paper: O. Barnich and
//! M. Van Droogenbroeck, "ViBe: A Universal Background Subtraction Algorithm
//! for Video Sequences", IEEE Trans. Image Processing 20(6), 2011.
//!
//! ViBe is covered by patents (US 8009918 B2, EP 2015252); see the README.
//! [`super::gaussian`] is the unencumbered alternative.
//!
//! Each pixel keeps N samples of past values. A pixel is background when at
//! least #min samples lie closer than R to its value; in colour, closer
//! than R x `color_radius_scale` in L1 distance over R, G and B, as the
//! authors' colour variant. A pixel no sample matches may still be the
//! background in shadow ([`super::shadow`]): it is marked apart, left out
//! of the silhouette and of the updates. A background pixel
//! replaces a random one of its own samples with probability 1/φ, and,
//! independently, a random sample of a random 8-neighbour with probability
//! 1/φ. The model starts from one frame: every sample is the value of a
//! random 8-neighbour (the paper) or the pixel's own (the authors' code),
//! optionally with uniform noise.
//!
//! Layout, for the cache: the model is N sample planes, each one image
//! (in colour the three channels of each 16-pixel group side by side). A
//! block of 64 pixels is compared plane by plane and stops as soon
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
use super::huge_pages;
use super::planes::Planes;
use super::postfilter::dilate;
use super::shadow::ShadowTest;
use super::subtractor::{FOREGROUND, SHADOW, Subtractor, check_planes, check_size};
use crate::config::{ShadowConfig, VibeConfig, VibeInit};

/// Pixels compared together; planes are padded to a whole number of blocks.
const BLOCK: usize = 64;

/// Pixels whose values of one channel are stored side by side (the shadow
/// test takes them together too).
const GROUP: usize = 16;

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
    /// Colour channels of the frames (1 gray, 3 colour).
    channels: usize,
    /// Length of each sample plane: pixels rounded up to whole blocks.
    stride: usize,
    /// `samples` planes of `channels * stride` bytes; in plane k, block b
    /// of 64 pixels holds their k-th samples' channel 0, then channel 1,
    /// then channel 2 ([`index`](Self::index)).
    model: Vec<u8>,
    samples: usize,
    /// A sample matches when its L1 distance over the channels is at most
    /// this (R - 1 in gray, so R = 256 fits; R x scale - 1 in colour).
    max_distance: u16,
    min_matches: u8,
    propagation: bool,
    /// The shadow test, when on (colour only: gray has no chromaticity).
    shadow: Option<ShadowTest>,
    /// Pixels within this many of a foreground or shadow pixel do not
    /// update, and the update mask built from the raw one, with its scratch.
    margin: usize,
    inhibit: Vec<u8>,
    scratch: Vec<u8>,
    /// Gaps between update events, indexed by 16 random bits: the inverse
    /// CDF of the geometric distribution with p = 1/φ at bin centres.
    gaps: Vec<u16>,
    rng: Xoshiro256PlusPlus,
}

impl Vibe {
    /// A model of `init`'s size and channels filled by neighbourhood
    /// sampling of `init`. `params` must be valid (the config checks them).
    pub fn new(
        params: &VibeConfig,
        shadow: &ShadowConfig,
        init: &Planes,
        rng: Xoshiro256PlusPlus,
    ) -> Self {
        let (width, height) = (init.width() as usize, init.height() as usize);
        let channels = init.channels();
        let stride = (width * height).div_ceil(BLOCK) * BLOCK;
        let samples = params.samples as usize;
        let max_distance = if channels == 1 {
            params.radius as u16 - 1
        } else {
            (params.radius as f64 * params.color_radius_scale).round() as u16 - 1
        };
        let mut vibe = Self {
            width,
            height,
            channels,
            stride,
            model: huge_pages::zeroed(samples * channels * stride),
            samples,
            max_distance,
            min_matches: params.min_matches as u8,
            propagation: params.propagation,
            shadow: (shadow.enabled && channels == 3).then(|| ShadowTest::new(shadow)),
            margin: params.update_margin as usize,
            inhibit: Vec::new(),
            scratch: Vec::new(),
            gaps: gap_table(params.subsampling),
            rng,
        };
        vibe.fill_from(init, params.init, params.init_noise);
        vibe
    }

    /// Fills every sample from `frame` (edges replicated, so border pixels
    /// sample from the image only): with the value of a random 8-neighbour
    /// (the paper; all channels of a sample from the same neighbour) or the
    /// pixel's own, each channel plus uniform noise in ±`noise`. The
    /// paper's neighbours make a model that tolerates a pixel of jitter but
    /// never holds the pixel's own value, so on fine texture (print,
    /// posters) a pixel unlike all its neighbours starts, and stays,
    /// foreground; the noise spreads a single noisy frame's copy over the
    /// range the sensor noise of later frames covers.
    fn fill_from(&mut self, frame: &Planes, init: VibeInit, noise: u32) {
        let (w, h, ch) = (self.width, self.height, self.channels);
        let pw = w + 2;
        let plen = pw * (h + 2);
        let mut padded = vec![0u8; ch * plen];
        for c in 0..ch {
            let src_plane = frame.plane(c);
            let dst_plane = &mut padded[c * plen..(c + 1) * plen];
            for y in 0..h + 2 {
                let src = y.clamp(1, h) - 1;
                let row = &src_plane[src * w..(src + 1) * w];
                let dst = &mut dst_plane[y * pw..(y + 1) * pw];
                dst[1..=w].copy_from_slice(row);
                dst[0] = row[0];
                dst[w + 1] = row[w - 1];
            }
        }
        let offsets = match init {
            VibeInit::Neighbours => NEIGHBOURS.map(|(dx, dy)| dy * pw as isize + dx),
            VibeInit::Pixel => [0; 8],
        };
        let span = 2 * noise + 1;
        let (mut bits, mut left) = (0u64, 0u32);
        let mut noise_bits = NoiseBits::default();
        for k in 0..self.samples {
            for y in 0..h {
                let centre = (y + 1) * pw + 1;
                for x in 0..w {
                    let from = if init == VibeInit::Neighbours {
                        if left == 0 {
                            bits = self.rng.next_u64();
                            left = 21;
                        }
                        let off = offsets[(bits & 7) as usize];
                        bits >>= 3;
                        left -= 1;
                        (centre + x).wrapping_add_signed(off)
                    } else {
                        centre + x
                    };
                    for c in 0..ch {
                        let v = padded[c * plen + from];
                        let at = self.index(k, c, y * w + x);
                        self.model[at] = if noise == 0 {
                            v
                        } else {
                            // Multiply-shift of 8 random bits onto 0..span.
                            let u = (noise_bits.next(&mut self.rng) * span) >> 8;
                            (v as i32 + u as i32 - noise as i32).clamp(0, 255) as u8
                        };
                    }
                }
            }
        }
    }

    /// Where channel `c` of pixel `p`'s sample `k` lives. The channels of
    /// a group of 16 pixels sit side by side (48 bytes in colour), so that
    /// an update event, which writes one pixel's channels into a random
    /// sample plane, touches one cache line or two rather than three: the
    /// model is 18 MB in colour, and the events' cache misses, as many in
    /// flight as the core allows, were most of the update's time (with
    /// the channels a page apart it was the page walks).
    #[inline(always)]
    fn index(&self, k: usize, c: usize, p: usize) -> usize {
        let ch = self.channels;
        k * ch * self.stride + (p / GROUP) * ch * GROUP + c * GROUP + p % GROUP
    }

    /// Foreground (255) where fewer than #min samples match, shadow (127)
    /// where the shadow test explains it, else 0.
    /// The block loop is plain code the compiler vectorises; where the CPU
    /// has AVX2 it runs compiled for it (32 bytes a step instead of the
    /// x86_64 baseline's 16), with the same integer results.
    fn segment(&self, frame: &Planes, mask: &mut [u8]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            unsafe { self.segment_avx2(frame, mask) };
            return;
        }
        self.segment_any(frame, mask);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn segment_avx2(&self, frame: &Planes, mask: &mut [u8]) {
        self.segment_any(frame, mask);
    }

    #[inline(always)]
    fn segment_any(&self, frame: &Planes, mask: &mut [u8]) {
        // A distance below 255 is compared in saturating bytes (twice the
        // lanes of u16): a sum that saturates is above the radius either way.
        match (self.channels, self.max_distance < u8::MAX as u16) {
            (1, true) => self.segment_planes::<1, u8>(frame, mask),
            (1, false) => self.segment_planes::<1, u16>(frame, mask),
            (_, true) => self.segment_planes::<3, u8>(frame, mask),
            (_, false) => self.segment_planes::<3, u16>(frame, mask),
        }
    }

    #[inline(always)]
    fn segment_planes<const C: usize, D: Distance>(&self, frame: &Planes, mask: &mut [u8]) {
        let n = frame.len();
        let full = n / BLOCK * BLOCK;
        let planes: [&[u8]; C] = std::array::from_fn(|c| frame.plane(c));
        for start in (0..full).step_by(BLOCK) {
            let f: [&[u8; BLOCK]; C] = std::array::from_fn(|c| {
                planes[c][start..start + BLOCK]
                    .try_into()
                    .expect("block inside the plane")
            });
            let m: &mut [u8; BLOCK] = (&mut mask[start..start + BLOCK])
                .try_into()
                .expect("exact chunk");
            self.segment_block::<C, D>(start, f, m);
        }
        if full < n {
            // The padding behind the last pixels holds zeros in every plane.
            let tail = n - full;
            let mut fb = [[0u8; BLOCK]; C];
            for c in 0..C {
                fb[c][..tail].copy_from_slice(&planes[c][full..]);
            }
            let f: [&[u8; BLOCK]; C] = std::array::from_fn(|c| &fb[c]);
            let mut m = [0u8; BLOCK];
            self.segment_block::<C, D>(full, f, &mut m);
            mask[full..].copy_from_slice(&m[..tail]);
        }
    }

    /// Sample `k`, channel `c` of the group of pixels from `start` (a
    /// multiple of [`GROUP`]).
    #[inline(always)]
    fn group(&self, k: usize, c: usize, start: usize) -> &[u8; GROUP] {
        self.model[self.index(k, c, start)..][..GROUP]
            .try_into()
            .expect("group inside the plane")
    }

    #[inline(always)]
    fn segment_block<const C: usize, D: Distance>(
        &self,
        start: usize,
        f: [&[u8; BLOCK]; C],
        m: &mut [u8; BLOCK],
    ) {
        let mut count = [0u8; BLOCK];
        let min = self.min_matches;
        let first = (min as usize).min(self.samples);
        // The first #min samples for the whole block: a background block
        // is settled after them.
        for k in 0..first {
            self.add_matches::<C, D, BLOCK>(k, start, 0, f, &mut count);
        }
        // The rest group by group, each only until all its pixels have
        // #min matches: where the arm's edge crosses a block, most of its
        // groups are background and stop here.
        for g in (0..BLOCK).step_by(GROUP) {
            let count: &mut [u8; GROUP] = (&mut count[g..g + GROUP])
                .try_into()
                .expect("group inside the block");
            for k in first..self.samples {
                // Branch-free minimum over the group, then one predictable branch.
                if count.iter().fold(u8::MAX, |a, &c| a.min(c)) >= min {
                    break;
                }
                self.add_matches::<C, D, GROUP>(k, start, g, f, count);
            }
        }
        for p in 0..BLOCK {
            m[p] = if count[p] >= min { 0 } else { FOREGROUND };
        }
        if let (Some(shadow), 3) = (&self.shadow, C) {
            for g in (0..BLOCK).step_by(GROUP) {
                self.shadow_group(shadow, start, g, [f[0], f[1], f[2]], m);
            }
        }
    }

    /// Counts sample `k`'s matches for pixels `at..at + W` of the block
    /// from `start` (`at` and `W` whole groups).
    #[inline(always)]
    fn add_matches<const C: usize, D: Distance, const W: usize>(
        &self,
        k: usize,
        start: usize,
        at: usize,
        f: [&[u8; BLOCK]; C],
        count: &mut [u8; W],
    ) {
        let r = D::radius(self.max_distance);
        let mut dist = [D::default(); W];
        for (c, fc) in f.iter().enumerate() {
            for g in (0..W).step_by(GROUP) {
                let sample = self.group(k, c, start + at + g);
                for q in 0..GROUP {
                    dist[g + q] = dist[g + q].plus(fc[at + g + q].abs_diff(sample[q]));
                }
            }
        }
        for p in 0..W {
            count[p] += (dist[p] <= r) as u8;
        }
    }

    /// The shadow test on pixels `at..at + GROUP` of the block from
    /// `start`, those of them still foreground: shadow where at least #min
    /// samples explain the pixel as their own colour in shadow. Lane-wise
    /// over the samples (the lines are still in L1 from segmentation), so
    /// a run of the arm's pixels, which no sample explains and which
    /// therefore try all N, costs a few vector steps per sample.
    #[inline(always)]
    fn shadow_group(
        &self,
        test: &ShadowTest,
        start: usize,
        at: usize,
        f: [&[u8; BLOCK]; 3],
        m: &mut [u8; BLOCK],
    ) {
        let m: &mut [u8; GROUP] = (&mut m[at..at + GROUP])
            .try_into()
            .expect("group inside the block");
        // A fold, not `contains`: 16 bytes are one vector compare, not a memchr call.
        if !m.iter().fold(false, |any, &v| any | (v == FOREGROUND)) {
            return;
        }
        let x: [[f32; GROUP]; 3] =
            std::array::from_fn(|c| std::array::from_fn(|p| f[c][at + p] as f32));
        // Each pixel's brightness and the range of sample brightness whose
        // ratio to it is in the band.
        let (mut lo, mut hi) = ([0u16; GROUP], [0u16; GROUP]);
        for p in 0..GROUP {
            let sx = f[0][at + p] as u16 + f[1][at + p] as u16 + f[2][at + p] as u16;
            [lo[p], hi[p]] = test.band_range(sx);
        }
        let fg: [bool; GROUP] = std::array::from_fn(|p| m[p] == FOREGROUND);
        let min = self.min_matches;
        let mut found = [0u8; GROUP];
        for k in 0..self.samples {
            let b: [&[u8; GROUP]; 3] = std::array::from_fn(|c| self.group(k, c, start + at));
            // Most of the arm's pixels are brighter than the wall behind
            // them or far darker: a sample outside the band of every pixel
            // still open explains none, and the integer band test costs a
            // fraction of the full one. (Plain loops and a fold over an
            // array: a fold over a range with this closure was not inlined
            // into the AVX2 build.)
            let mut open = [0u8; GROUP];
            for p in 0..GROUP {
                let sb = b[0][p] as u16 + b[1][p] as u16 + b[2][p] as u16;
                open[p] = (fg[p] & (found[p] < min) & (sb >= lo[p]) & (sb <= hi[p])) as u8;
            }
            if open.iter().fold(0, |any, &o| any | o) == 0 {
                continue;
            }
            for p in 0..GROUP {
                let bg = [b[0][p] as f32, b[1][p] as f32, b[2][p] as f32];
                found[p] += test.explains_f32([x[0][p], x[1][p], x[2][p]], bg) as u8;
            }
            if (0..GROUP).all(|p| !fg[p] | (found[p] >= min)) {
                break;
            }
        }
        for p in 0..GROUP {
            if fg[p] && found[p] >= min {
                m[p] = SHADOW;
            }
        }
    }

    /// The conservative update from the raw segmentation: each background
    /// pixel replaces one of its own samples (prob. 1/φ) and, independently,
    /// one sample of a random 8-neighbour (prob. 1/φ) with its value,
    /// unless propagation is off. Shadow pixels do not update: a model
    /// that learnt the arm's shadow would lose the arm where it passes
    /// over it. Nor do pixels within `update_margin` of the foreground
    /// (ViBe+'s inhibition at blob borders, Van Droogenbroeck and Paquot
    /// 2012): a blurred edge pixel that passes for background would
    /// otherwise write part of the arm's colour into the models of the
    /// arm's pixels next to it, and the silhouette erodes from its edges
    /// inwards wherever the arm is close to the background's colour.
    fn update(&mut self, frame: &Planes, mask: &[u8]) {
        let mut inhibit = std::mem::take(&mut self.inhibit);
        inhibit.clear();
        inhibit.extend_from_slice(mask);
        dilate(&mut inhibit, self.width, self.margin, &mut self.scratch);
        self.update_pass::<false>(frame, &inhibit);
        if self.propagation {
            self.update_pass::<true>(frame, &inhibit);
        }
        self.inhibit = inhibit;
    }

    /// One stream of update events, into the pixel's own model or into a
    /// neighbour's. The sample to replace is drawn once per row of the
    /// source pixels rather than per event: each pixel still replaces a
    /// uniformly chosen sample of its own with probability 1/φ (its
    /// process is the paper's; only pixels of one row now share the
    /// choice), and a row's writes land in one plane, in address order,
    /// where drawn per event they missed the cache one by one (the model
    /// is 18 MB in colour). Targets are still found a batch ahead and
    /// prefetched, and a batch is written while the next one's lines are
    /// on their way; writes happen in event order.
    fn update_pass<const NEIGHBOUR: bool>(&mut self, frame: &Planes, mask: &[u8]) {
        let (n, w, h, ch) = (frame.len(), self.width, self.height, self.channels);
        let data = frame.data();
        let (mut pos, mut x, mut y) = (0usize, 0usize, 0usize);
        // The sample this row's events replace, and the row it was drawn for.
        let (mut k, mut k_row) = (0usize, usize::MAX);
        // (first model byte to write, source pixel)
        let mut ready = [(0usize, 0usize); UPDATE_BATCH];
        let mut ready_len = 0;
        let mut next = [(0usize, 0usize); UPDATE_BATCH];
        loop {
            let mut next_len = 0;
            while next_len < UPDATE_BATCH {
                let bits = self.rng.next_u64();
                let skip = self.gap(bits) - 1;
                pos += skip;
                x += skip;
                while x >= w {
                    x -= w;
                    y += 1;
                }
                if pos >= n {
                    break;
                }
                if mask[pos] == 0 {
                    if y != k_row {
                        let draw = self.rng.next_u64();
                        (k, k_row) = (self.sample_index(draw), y);
                    }
                    let target = if NEIGHBOUR {
                        let (dx, dy) = NEIGHBOURS[(bits >> 48) as usize & 7];
                        // Off-image neighbours clamp to the nearest edge pixel.
                        let nx = x.saturating_add_signed(dx).min(w - 1);
                        let ny = y.saturating_add_signed(dy).min(h - 1);
                        ny * w + nx
                    } else {
                        pos
                    };
                    let at = self.index(k, 0, target);
                    // The first channel's line and the last's (the same or the next).
                    prefetch(&self.model[at]);
                    prefetch(&self.model[at + (ch - 1) * GROUP]);
                    next[next_len] = (at, pos);
                    next_len += 1;
                }
                pos += 1;
                x += 1;
                if x == w {
                    x = 0;
                    y += 1;
                }
            }
            self.write(&ready[..ready_len], data, n);
            ready = next;
            ready_len = next_len;
            if pos >= n {
                break;
            }
        }
        self.write(&ready[..ready_len], data, n);
    }

    /// Writes each event's pixel, every channel, into its sample.
    #[inline(always)]
    fn write(&mut self, events: &[(usize, usize)], data: &[u8], n: usize) {
        for &(at, src) in events {
            for c in 0..self.channels {
                self.model[at + c * GROUP] = data[c * n + src];
            }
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

    fn check(&self, frame: &Planes, mask: &GrayImage, what: &str) -> Result<(), VisionError> {
        let (w, h) = (self.width as u32, self.height as u32);
        check_planes(frame, w, h, self.channels)?;
        check_size(what, mask, w, h)
    }
}

impl Subtractor for Vibe {
    fn classify(&mut self, frame: &Planes, mask: &mut GrayImage) -> Result<(), VisionError> {
        self.check(frame, mask, "mask buffer")?;
        self.segment(frame, mask.pixels_mut());
        Ok(())
    }

    fn learn(&mut self, frame: &Planes, mask: &GrayImage) -> Result<(), VisionError> {
        self.check(frame, mask, "mask")?;
        self.update(frame, mask.pixels());
        Ok(())
    }

    /// Each pixel's first sample: a background value it has seen.
    fn references(&self, step: usize, out: &mut Vec<u32>) {
        out.clear();
        out.extend((0..self.width * self.height).step_by(step).map(|pixel| {
            (0..self.channels)
                .map(|c| self.model[self.index(0, c, pixel)] as u32)
                .sum::<u32>()
        }));
    }
}

/// A pixel's L1 distance to a sample, summed over the channels: saturating
/// bytes where the radius is below 255, else u16 (up to 3 x 255).
trait Distance: Copy + Default + PartialOrd {
    fn radius(r: u16) -> Self;
    fn plus(self, d: u8) -> Self;
}

impl Distance for u8 {
    #[inline(always)]
    fn radius(r: u16) -> Self {
        r as u8
    }
    #[inline(always)]
    fn plus(self, d: u8) -> Self {
        self.saturating_add(d)
    }
}

impl Distance for u16 {
    #[inline(always)]
    fn radius(r: u16) -> Self {
        r
    }
    #[inline(always)]
    fn plus(self, d: u8) -> Self {
        self + d as u16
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

/// Eight random bits at a time, cut from 64-bit draws.
#[derive(Default)]
struct NoiseBits {
    bits: u64,
    left: u32,
}

impl NoiseBits {
    #[inline(always)]
    fn next(&mut self, rng: &mut Xoshiro256PlusPlus) -> u32 {
        if self.left == 0 {
            self.bits = rng.next_u64();
            self.left = 8;
        }
        let b = (self.bits & 0xFF) as u32;
        self.bits >>= 8;
        self.left -= 1;
        b
    }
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
            color_radius_scale: 3.0,
            update_margin: 0,
            init: VibeInit::Neighbours,
            init_noise: 0,
        }
    }

    fn vibe(params: &VibeConfig, init: &Planes, seed: u64) -> Vibe {
        let shadow = ShadowConfig::default();
        Vibe::new(
            params,
            &shadow,
            init,
            Xoshiro256PlusPlus::seed_from_u64(seed),
        )
    }

    fn gray(w: u32, h: u32, v: u8) -> Planes {
        Planes::from_gray(&GrayImage::from_vec(w, h, vec![v; (w * h) as usize]).unwrap())
    }

    fn textured(w: u32, h: u32, seed: u64) -> Planes {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let base = if (x / 8 + y / 8) % 2 == 0 { 60 } else { 180 };
                (base + (rng.next_u32() % 7) as i32 - 3) as u8
            })
            .collect();
        Planes::from_gray(&GrayImage::from_vec(w, h, px).unwrap())
    }

    /// The definition, pixel by pixel, over all samples.
    fn reference_segment(v: &Vibe, frame: &Planes) -> Vec<u8> {
        let frame = frame.data();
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
        let mut v = vibe(&params(), &bg, 5);
        let mut frame = textured(37, 23, 2);
        for (i, p) in frame.data_mut().iter_mut().enumerate() {
            if i % 37 > 10 && i % 37 < 20 {
                *p = p.wrapping_add((i % 50) as u8);
            }
        }
        for _ in 0..20 {
            let mut mask = GrayImage::new(37, 23);
            let expected = reference_segment(&v, &frame);
            v.apply(&frame, &mut mask).unwrap();
            assert_eq!(mask.pixels(), &expected[..]);
        }
    }

    #[test]
    fn min_matches_and_radius_are_the_papers() {
        let bg = gray(64, 1, 100);
        let mut v = vibe(&params(), &bg, 1);
        // Pixel 0: exactly one sample within R; pixel 1: exactly two.
        for k in 0..20 {
            v.model[k * v.stride] = if k == 7 { 119 } else { 0 };
            v.model[k * v.stride + 1] = if k == 3 || k == 15 { 81 } else { 0 };
            v.model[k * v.stride + 2] = if k < 2 { 120 } else { 0 };
        }
        let mut mask = GrayImage::new(64, 1);
        v.segment(&bg, mask.pixels_mut());
        // |100 - 120| = 20 is not < R.
        assert_eq!(&mask.pixels()[..4], &[255, 0, 255, 0]);
    }

    #[test]
    fn a_static_scene_stays_background_and_an_intruder_is_found() {
        let bg = textured(96, 64, 3);
        let mut v = vibe(&params(), &bg, 9);
        let mut mask = GrayImage::new(96, 64);
        for s in 10..20 {
            v.apply(&textured(96, 64, s), &mut mask).unwrap();
            assert_eq!(mask.nonzero_fraction(), 0.0, "frame {s}");
        }
        let mut frame = textured(96, 64, 30);
        for y in 20..40 {
            for x in 30..60 {
                frame.data_mut()[y * 96 + x] = 255;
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
        let bg = gray(200, 100, 50);
        let mut v = vibe(&params(), &bg, 2);
        let frame = gray(200, 100, 60);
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
        let mut v = vibe(&no_prop, &bg, 2);
        v.apply(&frame, &mut mask).unwrap();
        let changed = v.model.iter().filter(|&&s| s == 60).count() as f64;
        let expected = 20_000.0 / 16.0;
        assert!(
            (changed - expected).abs() < 0.08 * expected,
            "{changed} vs {expected}"
        );
        // The first frame's samples come from the frame itself.
        let fresh = vibe(&params(), &frame, 2);
        assert!(fresh.model[..20_000].iter().all(|&s| s == 60));
    }

    #[test]
    fn pixel_init_keeps_fine_texture_that_neighbour_init_loses() {
        // A one-pixel checkerboard: every 8-neighbour of a dark pixel is
        // bright or diagonal-dark, so half its neighbour samples are wrong.
        let (w, h) = (64u32, 32u32);
        let board = colour(w, h, |i| {
            let (x, y) = (i % 64, i / 64);
            if (x + y) % 2 == 0 {
                [40, 50, 60]
            } else {
                [200, 190, 180]
            }
        });
        let noisy = VibeConfig {
            init: VibeInit::Pixel,
            init_noise: 10,
            ..params()
        };
        let v = vibe(&noisy, &board, 6);
        let n = (w * h) as usize;
        for k in 0..v.samples {
            for c in 0..3 {
                for p in 0..n {
                    let s = v.model[v.index(k, c, p)] as i32;
                    let x = board.plane(c)[p] as i32;
                    assert!((s - x).abs() <= 10, "sample {k} of pixel {p}: {s} vs {x}");
                }
            }
        }
        // The noise is spread, not a constant offset.
        let first: Vec<u8> = (0..v.samples).map(|k| v.model[v.index(k, 0, 0)]).collect();
        assert!(first.iter().min() < first.iter().max(), "{first:?}");
        let mut mask = GrayImage::new(w, h);
        let mut v = v;
        v.classify(&board, &mut mask).unwrap();
        assert_eq!(mask.nonzero_fraction(), 0.0);
        // The paper's neighbour init draws only the opposite colour for
        // 4 of 8 neighbours and the same for the diagonals: about half
        // the samples match, so this board passes too, but a pixel with
        // no like neighbour (a lone dot) does not.
        let dot = colour(w, h, |i| {
            if i == 64 * 10 + 20 {
                [230, 30, 30]
            } else {
                [90, 90, 90]
            }
        });
        let mut paper = vibe(&params(), &dot, 6);
        paper.classify(&dot, &mut mask).unwrap();
        assert_eq!(mask.pixels()[64 * 10 + 20], FOREGROUND);
        let mut own = vibe(&noisy, &dot, 6);
        own.classify(&dot, &mut mask).unwrap();
        assert_eq!(mask.nonzero_fraction(), 0.0);
    }

    #[test]
    fn neighbour_init_without_noise_is_unchanged_by_the_init_keys() {
        let bg = textured(48, 20, 4);
        let a = vibe(&params(), &bg, 3);
        let explicit = VibeConfig {
            init: VibeInit::Neighbours,
            init_noise: 0,
            ..params()
        };
        assert_eq!(a.model, vibe(&explicit, &bg, 3).model);
        // Noise on neighbours stays within the bound around some neighbour.
        let noisy = VibeConfig {
            init_noise: 5,
            ..params()
        };
        let v = vibe(&noisy, &bg, 3);
        assert_ne!(v.model, a.model);
        let px = bg.plane(0);
        for k in 0..v.samples {
            for y in 0..20usize {
                for x in 0..48usize {
                    let s = v.model[k * v.stride + y * 48 + x] as i32;
                    let near = NEIGHBOURS.iter().any(|&(dx, dy)| {
                        let nx = x.saturating_add_signed(dx).min(47);
                        let ny = y.saturating_add_signed(dy).min(19);
                        (px[ny * 48 + nx] as i32 - s).abs() <= 5
                    });
                    assert!(near, "sample {k} at ({x}, {y}): {s}");
                }
            }
        }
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
        let mut v = vibe(&params(), &bg, 1);
        let err = v
            .apply(&textured(16, 32, 1), &mut GrayImage::new(32, 16))
            .unwrap_err();
        assert!(err.to_string().contains("expected 32x16"), "{err}");
    }

    /// A colour frame: `rgb(i)` for pixel i.
    fn colour(w: u32, h: u32, rgb: impl Fn(usize) -> [u8; 3]) -> Planes {
        let mut p = Planes::new(w, h, 3);
        let n = (w * h) as usize;
        for i in 0..n {
            for (c, v) in rgb(i).into_iter().enumerate() {
                p.data_mut()[c * n + i] = v;
            }
        }
        p
    }

    #[test]
    fn colour_segmentation_is_the_l1_definition_and_sees_hue_at_equal_luma() {
        let wall = |i: usize| {
            let t = ((i * 7919) % 13) as u8;
            [190 + t, 120 + t, 60]
        };
        let (w, h) = (37u32, 23u32);
        let bg = colour(w, h, wall);
        let mut v = vibe(&params(), &bg, 4);
        assert_eq!(v.max_distance, 59);
        // Left half: a neutral grey of the wall's luma (about 135); right:
        // the wall itself with noise below the radius.
        let frame = colour(w, h, |i| {
            if (i % 37) < 18 {
                [135, 135, 135]
            } else {
                let [r, g, b] = wall(i);
                [r.saturating_add(3), g - 2, b + 4]
            }
        });
        let mut mask = GrayImage::new(w, h);
        let n = (w * h) as usize;
        let expected: Vec<u8> = (0..n)
            .map(|p| {
                let matches = (0..v.samples)
                    .filter(|&k| {
                        let d: u32 = (0..3)
                            .map(|c| {
                                let s = v.model[v.index(k, c, p)];
                                frame.plane(c)[p].abs_diff(s) as u32
                            })
                            .sum();
                        d <= v.max_distance as u32
                    })
                    .count();
                if matches >= 2 { 0 } else { 255 }
            })
            .collect();
        v.classify(&frame, &mut mask).unwrap();
        let plain: Vec<u8> = mask
            .pixels()
            .iter()
            .map(|&m| if m == SHADOW { 255 } else { m })
            .collect();
        assert_eq!(plain, expected);
        for (i, &m) in mask.pixels().iter().enumerate() {
            assert_eq!(m != 0, (i % 37) < 18, "pixel {i}");
        }
    }

    /// The definition in colour, pixel by pixel: background with #min
    /// samples within the L1 radius, else shadow where #min samples
    /// explain the pixel as themselves in shadow, else foreground.
    fn reference_colour(v: &Vibe, frame: &Planes) -> Vec<u8> {
        let test = v.shadow.as_ref().expect("the shadow test is on");
        (0..frame.len())
            .map(|p| {
                let x: [u8; 3] = std::array::from_fn(|c| frame.plane(c)[p]);
                let sample =
                    |k: usize| -> [u8; 3] { std::array::from_fn(|c| v.model[v.index(k, c, p)]) };
                let near = (0..v.samples)
                    .filter(|&k| {
                        let b = sample(k);
                        (0..3).map(|c| x[c].abs_diff(b[c]) as u16).sum::<u16>() <= v.max_distance
                    })
                    .count();
                let shadow = (0..v.samples)
                    .filter(|&k| test.explains(x, sample(k)))
                    .count();
                if near >= v.min_matches as usize {
                    0
                } else if shadow >= v.min_matches as usize {
                    SHADOW
                } else {
                    FOREGROUND
                }
            })
            .collect()
    }

    #[test]
    fn colour_segmentation_with_shadows_equals_the_definition_in_bytes_and_in_u16() {
        // 37x23: the tail block runs too. Radius 59 is compared in
        // saturating bytes, 257 in u16.
        let (w, h) = (37u32, 23u32);
        let bg = |i: usize| {
            [
                (40 + i * 37 % 180) as u8,
                (60 + i * 53 % 150) as u8,
                (30 + i * 11 % 200) as u8,
            ]
        };
        for radius in [20, 86] {
            let mut v = vibe(&VibeConfig { radius, ..params() }, &colour(w, h, bg), 9);
            assert_eq!(v.max_distance < 255, radius == 20);
            for round in 0..6u64 {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(round);
                // Per pixel: the background with noise, in shadow, or anything.
                let pixels: Vec<[u8; 3]> = (0..(w * h) as usize)
                    .map(|i| {
                        let b = bg(i);
                        match rng.next_u32() % 3 {
                            0 => b.map(|c| c.saturating_add((i % 5) as u8)),
                            1 => b.map(|c| (c as f32 * 0.6) as u8),
                            // Far from any background value.
                            _ if b[0] < 128 => [255, 255, 255],
                            _ => [0, 0, 0],
                        }
                    })
                    .collect();
                let frame = colour(w, h, |i| pixels[i]);
                let expected = reference_colour(&v, &frame);
                let mut mask = GrayImage::new(w, h);
                v.apply(&frame, &mut mask).unwrap();
                assert_eq!(
                    mask.pixels(),
                    &expected[..],
                    "radius {radius}, round {round}"
                );
                let count = |m: u8| expected.iter().filter(|&&e| e == m).count();
                // At radius 257 the shadows lie within the radius.
                let shadows = if radius == 20 { 20 } else { 0 };
                assert!(
                    count(FOREGROUND) > 20 && count(SHADOW) >= shadows,
                    "radius {radius}"
                );
            }
        }
    }

    #[test]
    fn a_shadow_is_background_and_a_dark_object_is_not() {
        let wall = |_| [180, 150, 90];
        let bg = colour(64, 2, wall);
        let mut v = vibe(&params(), &bg, 7);
        // Row 0: the wall at 60 % of its light (a cast shadow); row 1: a
        // neutral grey object just as dark.
        let frame = colour(64, 2, |i| if i < 64 { [108, 90, 54] } else { [84, 84, 84] });
        let mut mask = GrayImage::new(64, 2);
        v.classify(&frame, &mut mask).unwrap();
        assert!(mask.pixels()[..64].iter().all(|&m| m == SHADOW));
        assert!(mask.pixels()[64..].iter().all(|&m| m == FOREGROUND));
        // Too dark for the band: a covered lens is not a shadow.
        let black = colour(64, 2, |_| [36, 30, 18]);
        v.classify(&black, &mut mask).unwrap();
        assert!(mask.pixels().iter().all(|&m| m == FOREGROUND));
        // Shadows leave the model alone.
        let before = v.model.clone();
        v.learn(&frame, &mask).unwrap();
        assert_eq!(v.model[..64], before[..64]);
    }

    #[test]
    fn colour_updates_write_all_three_channels_of_a_sample() {
        let bg = colour(200, 100, |_| [50, 60, 70]);
        let mut v = vibe(&params(), &bg, 3);
        let frame = colour(200, 100, |_| [52, 63, 69]);
        let mut mask = GrayImage::new(200, 100);
        v.apply(&frame, &mut mask).unwrap();
        let mut changed = 0;
        for k in 0..v.samples {
            for p in 0..20_000 {
                let s: Vec<u8> = (0..3).map(|c| v.model[v.index(k, c, p)]).collect();
                assert!(s == [50, 60, 70] || s == [52, 63, 69], "{s:?}");
                changed += (s[0] == 52) as usize;
            }
        }
        let expected = 2.0 * 20_000.0 / 16.0;
        assert!(
            (changed as f64 - expected).abs() < 0.06 * expected,
            "{changed}"
        );
    }
}
