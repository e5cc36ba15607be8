//! Optional clean-up of a 0/255 mask after subtraction: 3x3 median, opening
//! and closing (separable, edges replicated), and hole filling. The model
//! updates never see this: ViBe learns from its raw segmentation.

use visroad_camera::GrayImage;

use super::scan::{next_nonzero, next_zero};
use crate::config::PostFilterStep;

/// The configured steps and their scratch buffers.
pub struct PostFilter {
    steps: Vec<PostFilterStep>,
    scratch: Vec<u8>,
    holes: HoleFiller,
}

impl PostFilter {
    pub fn new(steps: &[PostFilterStep]) -> Self {
        Self {
            steps: steps.to_vec(),
            scratch: Vec::new(),
            holes: HoleFiller::default(),
        }
    }

    /// Runs every step on `mask` in place.
    pub fn apply(&mut self, mask: &mut GrayImage) {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        if w == 0 || h == 0 {
            return;
        }
        self.scratch.resize(w * h, 0);
        let m = mask.pixels_mut();
        // Every step keeps an empty mask empty.
        let Some(mut b) = bounds(m, w) else {
            return;
        };
        let s = &mut self.scratch;
        // A 3x3 window changes pixels at most one beyond the set ones, so
        // each works on the box grown by one and leaves the rest alone: the
        // arm's box is a small part of the frame.
        for step in &self.steps {
            match step {
                // Majority of 9: column sums of 0/1, then row sums >= 5.
                PostFilterStep::Median3 => separable3(m, s, w, b.grow(w, h), count3, majority),
                PostFilterStep::Open3 => {
                    separable3(m, s, w, b.grow(w, h), min3, min3);
                    separable3(m, s, w, b.grow(w, h), max3, max3);
                }
                PostFilterStep::Close3 => {
                    separable3(m, s, w, b.grow(w, h), max3, max3);
                    separable3(m, s, w, b.grow(w, h), min3, min3);
                }
                PostFilterStep::Close7 => {
                    // A 7x7 square is three 3x3 ones in a row.
                    for _ in 0..3 {
                        separable3(m, s, w, b.grow(w, h), max3, max3);
                    }
                    for _ in 0..3 {
                        separable3(m, s, w, b.grow(w, h), min3, min3);
                    }
                }
                PostFilterStep::FillHoles => self.holes.fill(m, w, &b),
            }
        }
    }
}

/// Grows the set pixels of `mask` (`w` pixels wide) by `times` pixels in
/// every direction (a square of side 2·times + 1), in place.
pub fn dilate(mask: &mut [u8], w: usize, times: usize, scratch: &mut Vec<u8>) {
    if w == 0 || mask.is_empty() {
        return;
    }
    let h = mask.len() / w;
    scratch.resize(mask.len(), 0);
    let Some(mut b) = bounds(mask, w) else {
        return;
    };
    for _ in 0..times {
        separable3(mask, scratch, w, b.grow(w, h), max3, max3);
    }
}

#[inline(always)]
fn count3(a: u8, b: u8, c: u8) -> u8 {
    (a & 1) + (b & 1) + (c & 1)
}

#[inline(always)]
fn majority(a: u8, b: u8, c: u8) -> u8 {
    if a + b + c >= 5 { 255 } else { 0 }
}

#[inline(always)]
fn min3(a: u8, b: u8, c: u8) -> u8 {
    a.min(b).min(c)
}

#[inline(always)]
fn max3(a: u8, b: u8, c: u8) -> u8 {
    a.max(b).max(c)
}

/// `img = horiz(vert(img))` over 3x3 neighbourhoods, edges replicated,
/// for the pixels inside `b`: `vert` combines each pixel with the ones
/// above and below into `scratch`, `horiz` combines left, centre and right
/// of that back into `img`.
fn separable3(
    img: &mut [u8],
    scratch: &mut [u8],
    w: usize,
    b: Bounds,
    vert: impl Fn(u8, u8, u8) -> u8,
    horiz: impl Fn(u8, u8, u8) -> u8,
) {
    let h = img.len() / w;
    // Columns the horizontal step reads: the box and one more on each side.
    let (v0, v1) = (b.x0.saturating_sub(1), (b.x1 + 1).min(w));
    for y in b.y0..b.y1 {
        let up = &img[y.saturating_sub(1) * w..][v0..v1];
        let mid = &img[y * w..][v0..v1];
        let down = &img[(y + 1).min(h - 1) * w..][v0..v1];
        for (((s, &a), &b), &c) in scratch[y * w..][v0..v1]
            .iter_mut()
            .zip(up)
            .zip(mid)
            .zip(down)
        {
            *s = vert(a, b, c);
        }
    }
    let (i0, i1) = (b.x0.max(1), b.x1.min(w - 1));
    for y in b.y0..b.y1 {
        let src = &scratch[y * w..][..w];
        let row = &mut img[y * w..][..w];
        if i0 < i1 {
            for (((o, &a), &b), &c) in row[i0..i1]
                .iter_mut()
                .zip(&src[i0 - 1..i1 - 1])
                .zip(&src[i0..i1])
                .zip(&src[i0 + 1..i1 + 1])
            {
                *o = horiz(a, b, c);
            }
        }
        for x in [b.x0, b.x1 - 1] {
            if x < i0 || x >= i1 {
                row[x] = horiz(src[x.saturating_sub(1)], src[x], src[(x + 1).min(w - 1)]);
            }
        }
    }
}

/// Rows `y0..y1` and columns `x0..x1` of a box that holds every set pixel.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl Bounds {
    /// Grows the box by one pixel on every side, within the `w x h` image,
    /// and returns the grown box.
    fn grow(&mut self, w: usize, h: usize) -> Self {
        *self = Self {
            x0: self.x0.saturating_sub(1),
            x1: (self.x1 + 1).min(w),
            y0: self.y0.saturating_sub(1),
            y1: (self.y1 + 1).min(h),
        };
        *self
    }
}

/// The tight box of the non-zero pixels, or `None` when there are none.
fn bounds(img: &[u8], w: usize) -> Option<Bounds> {
    let mut b = Bounds {
        x0: w,
        x1: 0,
        y0: usize::MAX,
        y1: 0,
    };
    for (y, row) in img.chunks_exact(w).enumerate() {
        let first = next_nonzero(row, 0);
        if first == w {
            continue;
        }
        b.x0 = b.x0.min(first);
        b.x1 = b.x1.max(last_nonzero(row) + 1);
        b.y0 = b.y0.min(y);
        b.y1 = y + 1;
    }
    (b.y1 > 0).then_some(b)
}

/// Index of the last non-zero byte of a row that has one.
fn last_nonzero(row: &[u8]) -> usize {
    let mut end = row.len();
    while end >= 64 && row[end - 64..end].iter().fold(0, |a, &b| a | b) == 0 {
        end -= 64;
    }
    row[..end].iter().rposition(|&p| p != 0).unwrap_or(0)
}

/// Fills background regions (4-connected) that do not touch the image
/// border, by union-find over the background runs of each row. Only the
/// box around the set pixels is looked at: everything outside it is
/// background connected to the border, so a run touching the box's edge
/// is connected to the border too.
#[derive(Default)]
struct HoleFiller {
    /// (row, start, end) of every background run.
    runs: Vec<(u32, u32, u32)>,
    parent: Vec<u32>,
    /// Whether a run's set reaches the border (valid at roots).
    outside: Vec<bool>,
}

impl HoleFiller {
    fn fill(&mut self, img: &mut [u8], w: usize, b: &Bounds) {
        self.runs.clear();
        self.parent.clear();
        self.outside.clear();
        let mut prev = 0..0;
        for y in b.y0..b.y1 {
            let row = &img[y * w..][..b.x1];
            let first = self.runs.len();
            let mut x = b.x0;
            while x < b.x1 {
                let start = next_zero(row, x);
                if start == b.x1 {
                    break;
                }
                let end = next_nonzero(row, start);
                let id = self.runs.len() as u32;
                self.runs.push((y as u32, start as u32, end as u32));
                self.parent.push(id);
                let edge = y == b.y0 || y + 1 == b.y1 || start == b.x0 || end == b.x1;
                self.outside.push(edge);
                x = end;
            }
            let cur = first..self.runs.len();
            self.join_overlaps(prev, cur.clone());
            prev = cur;
        }
        for i in 0..self.runs.len() {
            let root = self.find(i as u32) as usize;
            if !self.outside[root] {
                let (y, s, e) = self.runs[i];
                img[y as usize * w + s as usize..y as usize * w + e as usize].fill(255);
            }
        }
    }

    /// Unions every run of `cur` with the runs of the row above it shares a column with.
    fn join_overlaps(&mut self, prev: std::ops::Range<usize>, cur: std::ops::Range<usize>) {
        let (mut i, mut j) = (prev.start, cur.start);
        while i < prev.end && j < cur.end {
            let (_, ps, pe) = self.runs[i];
            let (_, cs, ce) = self.runs[j];
            if ps < ce && cs < pe {
                self.union(i as u32, j as u32);
            }
            if pe < ce { i += 1 } else { j += 1 }
        }
    }

    fn find(&mut self, mut a: u32) -> u32 {
        while self.parent[a as usize] != a {
            let grand = self.parent[self.parent[a as usize] as usize];
            self.parent[a as usize] = grand;
            a = grand;
        }
        a
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi as usize] = lo;
            self.outside[lo as usize] |= self.outside[hi as usize];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(rows: &[&str]) -> GrayImage {
        let w = rows[0].len() as u32;
        let px = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| if b == b'#' { 255 } else { 0 }))
            .collect();
        GrayImage::from_vec(w, rows.len() as u32, px).unwrap()
    }

    fn run(steps: &[PostFilterStep], rows: &[&str]) -> GrayImage {
        let mut m = img(rows);
        PostFilter::new(steps).apply(&mut m);
        m
    }

    /// Each step by its definition, pixel by pixel, edges replicated.
    fn reference(step: PostFilterStep, m: &GrayImage) -> GrayImage {
        let (w, h) = (m.width() as i64, m.height() as i64);
        let px =
            |img: &[u8], x: i64, y: i64| img[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let window = |img: &[u8], op: fn(&[u8; 9]) -> u8| -> Vec<u8> {
            (0..h * w)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    let mut n = [0u8; 9];
                    for (k, v) in n.iter_mut().enumerate() {
                        *v = px(img, x + k as i64 % 3 - 1, y + k as i64 / 3 - 1);
                    }
                    op(&n)
                })
                .collect()
        };
        let min: fn(&[u8; 9]) -> u8 = |n| *n.iter().min().unwrap();
        let max: fn(&[u8; 9]) -> u8 = |n| *n.iter().max().unwrap();
        let maj: fn(&[u8; 9]) -> u8 = |n| {
            if n.iter().filter(|&&v| v != 0).count() >= 5 {
                255
            } else {
                0
            }
        };
        let out = match step {
            PostFilterStep::Median3 => window(m.pixels(), maj),
            PostFilterStep::Open3 => window(&window(m.pixels(), min), max),
            PostFilterStep::Close3 => window(&window(m.pixels(), max), min),
            PostFilterStep::Close7 => {
                let grown = window(&window(&window(m.pixels(), max), max), max);
                window(&window(&window(&grown, min), min), min)
            }
            PostFilterStep::FillHoles => unreachable!("not a window filter"),
        };
        GrayImage::from_vec(m.width(), m.height(), out).unwrap()
    }

    #[test]
    fn window_filters_match_their_definition_on_random_blobs() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        for (w, h) in [(23, 17), (64, 9), (5, 40), (1, 7)] {
            for _ in 0..20 {
                // A random box of random fill, sometimes touching the border.
                let (x0, y0) = (rng.random_range(0..w), rng.random_range(0..h));
                let (x1, y1) = (rng.random_range(x0..w) + 1, rng.random_range(y0..h) + 1);
                let p = rng.random_range(0.2..0.9);
                let mut m = GrayImage::new(w as u32, h as u32);
                for y in y0..y1 {
                    for x in x0..x1 {
                        if rng.random_bool(p) {
                            m.pixels_mut()[y * w + x] = 255;
                        }
                    }
                }
                for step in [
                    PostFilterStep::Median3,
                    PostFilterStep::Open3,
                    PostFilterStep::Close3,
                    PostFilterStep::Close7,
                ] {
                    let mut got = m.clone();
                    PostFilter::new(&[step]).apply(&mut got);
                    assert_eq!(got, reference(step, &m), "{step:?} on {w}x{h}");
                }
            }
        }
    }

    #[test]
    fn hole_filling_matches_a_flood_fill_from_the_border() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(8);
        for (w, h) in [(31, 19), (8, 8), (40, 3)] {
            for _ in 0..30 {
                let (x0, y0) = (rng.random_range(0..w), rng.random_range(0..h));
                let (x1, y1) = (rng.random_range(x0..w) + 1, rng.random_range(y0..h) + 1);
                let mut m = GrayImage::new(w as u32, h as u32);
                for y in y0..y1 {
                    for x in x0..x1 {
                        if rng.random_bool(0.6) {
                            m.pixels_mut()[y * w + x] = 255;
                        }
                    }
                }
                // Background reachable from the border stays; the rest is filled.
                let px = m.pixels();
                let mut reached = vec![false; w * h];
                let mut todo: Vec<usize> = (0..w * h)
                    .filter(|&i| {
                        px[i] == 0 && (i % w == 0 || i % w == w - 1 || i / w == 0 || i / w == h - 1)
                    })
                    .collect();
                while let Some(i) = todo.pop() {
                    if reached[i] {
                        continue;
                    }
                    reached[i] = true;
                    let (x, y) = (i % w, i / w);
                    let near = [
                        (x > 0, i.wrapping_sub(1)),
                        (x + 1 < w, i + 1),
                        (y > 0, i.wrapping_sub(w)),
                        (y + 1 < h, i + w),
                    ];
                    todo.extend(
                        near.iter()
                            .filter(|(ok, j)| *ok && px[*j] == 0)
                            .map(|&(_, j)| j),
                    );
                }
                let want: Vec<u8> = (0..w * h)
                    .map(|i| if reached[i] { 0 } else { 255 })
                    .collect();
                let mut got = m.clone();
                PostFilter::new(&[PostFilterStep::FillHoles]).apply(&mut got);
                assert_eq!(got.pixels(), &want[..], "{w}x{h}");
            }
        }
    }

    #[test]
    fn median_removes_specks_fills_pinholes_and_rounds_corners() {
        let out = run(
            &[PostFilterStep::Median3],
            &[
                "#.........",
                "..........",
                "...#####..",
                "...##.##..",
                "...#####..",
                "...#####..",
                "..........",
            ],
        );
        let want = img(&[
            "..........",
            "..........",
            "....###...",
            "...#####..",
            "...#####..",
            "....###...",
            "..........",
        ]);
        assert_eq!(out, want);
    }

    #[test]
    fn opening_and_closing() {
        let rows = ["........", ".####...", ".####.#.", ".####...", "........"];
        let opened = run(&[PostFilterStep::Open3], &rows);
        assert_eq!(
            opened,
            img(&["........", ".####...", ".####...", ".####...", "........"])
        );
        let closed = run(
            &[PostFilterStep::Close3],
            &[
                "..........",
                "..........",
                "..##.##...",
                "..##.##...",
                "..........",
                "..........",
            ],
        );
        assert_eq!(
            closed,
            img(&[
                "..........",
                "..........",
                "..#####...",
                "..#####...",
                "..........",
                ".........."
            ])
        );
    }

    #[test]
    fn holes_are_filled_but_open_bays_and_the_border_are_not() {
        let out = run(
            &[PostFilterStep::FillHoles],
            &[
                "..........",
                ".#####....",
                ".#..##.##.",
                ".#####.#..",
                "........#.",
                "##.......#",
                ".#........",
            ],
        );
        let want = img(&[
            "..........",
            ".#####....",
            ".#####.##.",
            ".#####.#..",
            "........#.",
            "##.......#",
            ".#........",
        ]);
        assert_eq!(out, want);
    }

    #[test]
    fn a_ring_of_foreground_encloses_a_diagonal_gap_only_under_4_connectivity() {
        // The inner pixel touches the outside only diagonally: a hole.
        let out = run(
            &[PostFilterStep::FillHoles],
            &["......", ".##...", "#..#..", ".##...", "......"],
        );
        assert_eq!(
            out,
            img(&["......", ".##...", "####..", ".##...", "......"])
        );
    }
}
