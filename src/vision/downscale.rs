//! Area averaging of a silhouette from the capture size down to the feature
//! grid (640x480 → 220x165 by default): each output cell gets the fraction
//! of its area that set pixels cover, with exact area weights although
//! 640/220 is not an integer.
//!
//! Along one axis of L input pixels and M cells (g = gcd(L, M)), measure in
//! units of 1/(M/g) pixel: pixel i spans [i·M/g, (i+1)·M/g), cell j spans
//! [j·L/g, (j+1)·L/g). Since M ≤ L a pixel overlaps at most two cells, with
//! integer weights. A cell's weights sum to (L/g) per axis, so the fill
//! fraction is an integer sum over (Lx/g)·(Ly/g); for 640→220 that is
//! k/1024, exact in f32. Each row is taken as runs of set pixels, so past
//! a quick scan for them the cost follows the silhouette's outline, not
//! its area.

use visroad_camera::GrayImage;

use super::VisionError;
use super::scan::{next_nonzero, next_zero};
use super::subtractor::check_size;

/// Where one input pixel's units go along an axis: `w0` to cell `cell`,
/// `w1` to cell `cell + 1` (0 when the pixel lies inside one cell). The
/// downscaler keeps these for rows; columns are handled run by run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Split {
    cell: u32,
    w0: u32,
    w1: u32,
}

fn splits(input: u32, output: u32) -> Vec<Split> {
    let g = gcd(input, output);
    let (pixel, cell) = (output / g, input / g);
    (0..input)
        .map(|i| {
            let start = i * pixel;
            let j = start / cell;
            let boundary = (j + 1) * cell;
            let w0 = pixel.min(boundary - start);
            Split {
                cell: j,
                w0,
                w1: pixel - w0,
            }
        })
        .collect()
}

fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// A fixed input and output size with its weight tables and buffers.
pub struct Downscaler {
    in_w: u32,
    in_h: u32,
    out_w: usize,
    out_h: usize,
    /// Units per input pixel and per output cell along x.
    pixel_units: usize,
    cell_units: usize,
    ys: Vec<Split>,
    /// 1 / (units per cell).
    inv_area: f32,
    /// Weighted sums of one input row per output column.
    row: Vec<u32>,
    /// Weighted sums per output cell (+1 spill row).
    acc: Vec<u32>,
}

impl Downscaler {
    /// `out` must be within 1..=`input` per axis (the config checks it).
    pub fn new(input: (u32, u32), out: (u32, u32)) -> Self {
        let (in_w, in_h) = input;
        let (out_w, out_h) = out;
        let area = (in_w / gcd(in_w, out_w)) as f64 * (in_h / gcd(in_h, out_h)) as f64;
        Self {
            in_w,
            in_h,
            out_w: out_w as usize,
            out_h: out_h as usize,
            pixel_units: (out_w / gcd(in_w, out_w)) as usize,
            cell_units: (in_w / gcd(in_w, out_w)) as usize,
            ys: splits(in_h, out_h),
            inv_area: (1.0 / area) as f32,
            row: vec![0; out_w as usize],
            acc: vec![0; out_w as usize * (out_h as usize + 1)],
        }
    }

    /// Number of output cells.
    pub fn len(&self) -> usize {
        self.out_w * self.out_h
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Fill fraction per output cell, row-major, of the non-zero pixels of `mask`.
    pub fn apply(&mut self, mask: &GrayImage, out: &mut [f32]) -> Result<(), VisionError> {
        check_size("mask", mask, self.in_w, self.in_h)?;
        assert_eq!(
            out.len(),
            self.len(),
            "output buffer of the downscaled size"
        );
        self.acc.fill(0);
        let w = self.in_w as usize;
        let (pu, cu) = (self.pixel_units, self.cell_units);
        for (y, pixels) in mask.pixels().chunks_exact(w).enumerate() {
            let (mut lo, mut hi) = (usize::MAX, 0);
            let mut x = next_nonzero(pixels, 0);
            while x < w {
                let end = next_zero(pixels, x);
                // The run [x, end) in units, spread over cells c0..=c1.
                let (u0, u1) = (x * pu, end * pu);
                let (c0, c1) = (u0 / cu, (u1 - 1) / cu);
                if c0 == c1 {
                    self.row[c0] += (u1 - u0) as u32;
                } else {
                    self.row[c0] += ((c0 + 1) * cu - u0) as u32;
                    for v in &mut self.row[c0 + 1..c1] {
                        *v += cu as u32;
                    }
                    self.row[c1] += (u1 - c1 * cu) as u32;
                }
                lo = lo.min(c0);
                hi = hi.max(c1);
                x = next_nonzero(pixels, end);
            }
            if lo > hi {
                continue;
            }
            let sy = self.ys[y];
            let top = sy.cell as usize * self.out_w;
            for (jx, v) in self.row[lo..=hi].iter_mut().enumerate() {
                let j = top + lo + jx;
                self.acc[j] += sy.w0 * *v;
                self.acc[j + self.out_w] += sy.w1 * *v;
                *v = 0;
            }
        }
        // Exact for the default grid: sums below 2^24 times 1/1024.
        let inv = self.inv_area;
        for (o, &a) in out.iter_mut().zip(&self.acc[..self.len()]) {
            *o = a as f32 * inv;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    use super::*;

    /// Fill fractions by geometry: overlap of each pixel square with each cell, in f64.
    fn reference(mask: &GrayImage, ow: usize, oh: usize) -> Vec<f64> {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let (sx, sy) = (w as f64 / ow as f64, h as f64 / oh as f64);
        let overlap = |a0: f64, a1: f64, b0: f64, b1: f64| (a1.min(b1) - a0.max(b0)).max(0.0);
        let mut out = vec![0.0; ow * oh];
        for y in 0..h {
            for x in 0..w {
                if mask.pixels()[y * w + x] == 0 {
                    continue;
                }
                for (j, o) in out.iter_mut().enumerate() {
                    let (cx, cy) = ((j % ow) as f64, (j / ow) as f64);
                    let ox = overlap(x as f64, x as f64 + 1.0, cx * sx, (cx + 1.0) * sx);
                    let oy = overlap(y as f64, y as f64 + 1.0, cy * sy, (cy + 1.0) * sy);
                    *o += ox * oy / (sx * sy);
                }
            }
        }
        out
    }

    #[test]
    fn weights_split_pixels_exactly() {
        let s = splits(640, 220);
        // 32 input pixels make 11 cells; each pixel is 11 units, each cell 32.
        assert_eq!(
            s[0],
            Split {
                cell: 0,
                w0: 11,
                w1: 0
            }
        );
        assert_eq!(
            s[2],
            Split {
                cell: 0,
                w0: 10,
                w1: 1
            }
        );
        assert_eq!(
            s[639],
            Split {
                cell: 219,
                w0: 11,
                w1: 0
            }
        );
        let mut per_cell = vec![0u32; 221];
        for p in &s {
            per_cell[p.cell as usize] += p.w0;
            per_cell[p.cell as usize + 1] += p.w1;
        }
        assert!(per_cell[..220].iter().all(|&u| u == 32));
        assert_eq!(per_cell[220], 0);
    }

    #[test]
    fn matches_the_geometric_reference_on_random_masks() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        for (w, h, ow, oh) in [
            (64, 48, 22, 17),
            (37, 29, 37, 29),
            (50, 30, 7, 4),
            (16, 16, 1, 1),
        ] {
            let px = (0..w * h)
                .map(|_| if rng.random_bool(0.3) { 255 } else { 0 })
                .collect();
            let mask = GrayImage::from_vec(w, h, px).unwrap();
            let mut d = Downscaler::new((w, h), (ow, oh));
            let mut out = vec![0.0; d.len()];
            d.apply(&mask, &mut out).unwrap();
            let want = reference(&mask, ow as usize, oh as usize);
            for (a, b) in out.iter().zip(&want) {
                assert!(
                    (*a as f64 - b).abs() < 1e-6,
                    "{w}x{h}->{ow}x{oh}: {a} vs {b}"
                );
            }
            // Repeated use gives the same answer (buffers are reset).
            let mut again = vec![0.0; d.len()];
            d.apply(&mask, &mut again).unwrap();
            assert_eq!(out, again);
        }
    }

    #[test]
    fn full_and_empty_masks_and_the_default_grid() {
        let mut d = Downscaler::new((640, 480), (220, 165));
        let mut out = vec![0.5; 36300];
        d.apply(
            &GrayImage::from_vec(640, 480, vec![255; 307_200]).unwrap(),
            &mut out,
        )
        .unwrap();
        assert!(out.iter().all(|&v| v == 1.0));
        d.apply(&GrayImage::new(640, 480), &mut out).unwrap();
        assert!(out.iter().all(|&v| v == 0.0));
        let mut one = GrayImage::new(640, 480);
        one.pixels_mut()[2] = 255; // splits 10/1 between cells 0 and 1 of row 0
        d.apply(&one, &mut out).unwrap();
        assert_eq!((out[0], out[1]), (110.0 / 1024.0, 11.0 / 1024.0));
        let err = d.apply(&GrayImage::new(320, 240), &mut out).unwrap_err();
        assert!(err.to_string().contains("expected 640x480"), "{err}");
    }
}
