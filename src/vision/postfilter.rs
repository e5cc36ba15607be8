//! Optional clean-up of a 0/255 mask after subtraction: 3x3 median, opening
//! and closing (separable, edges replicated), and hole filling. The model
//! updates never see this: ViBe learns from its raw segmentation.

use visroad_camera::GrayImage;

use super::scan::next_nonzero;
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
        for step in &self.steps {
            let m = mask.pixels_mut();
            match step {
                // Majority of 9: column sums of 0/1, then row sums >= 5.
                PostFilterStep::Median3 => separable3(
                    m,
                    &mut self.scratch,
                    w,
                    |a, b, c| (a & 1) + (b & 1) + (c & 1),
                    |a, b, c| if a + b + c >= 5 { 255 } else { 0 },
                ),
                PostFilterStep::Open3 => {
                    separable3(m, &mut self.scratch, w, min3, min3);
                    separable3(m, &mut self.scratch, w, max3, max3);
                }
                PostFilterStep::Close3 => {
                    separable3(m, &mut self.scratch, w, max3, max3);
                    separable3(m, &mut self.scratch, w, min3, min3);
                }
                PostFilterStep::FillHoles => self.holes.fill(m, w),
            }
        }
    }
}

#[inline(always)]
fn min3(a: u8, b: u8, c: u8) -> u8 {
    a.min(b).min(c)
}

#[inline(always)]
fn max3(a: u8, b: u8, c: u8) -> u8 {
    a.max(b).max(c)
}

/// `img = horiz(vert(img))` over 3x3 neighbourhoods, edges replicated:
/// `vert` combines each pixel with the ones above and below into `scratch`,
/// `horiz` combines left, centre and right of that back into `img`.
fn separable3(
    img: &mut [u8],
    scratch: &mut [u8],
    w: usize,
    vert: impl Fn(u8, u8, u8) -> u8,
    horiz: impl Fn(u8, u8, u8) -> u8,
) {
    let h = img.len() / w;
    for y in 0..h {
        let up = &img[y.saturating_sub(1) * w..][..w];
        let mid = &img[y * w..][..w];
        let down = &img[(y + 1).min(h - 1) * w..][..w];
        for (((s, &a), &b), &c) in scratch[y * w..][..w].iter_mut().zip(up).zip(mid).zip(down) {
            *s = vert(a, b, c);
        }
    }
    for (row, src) in img.chunks_exact_mut(w).zip(scratch.chunks_exact(w)) {
        if w == 1 {
            row[0] = horiz(src[0], src[0], src[0]);
            continue;
        }
        for (((o, &a), &b), &c) in row[1..w - 1]
            .iter_mut()
            .zip(&src[..w - 2])
            .zip(&src[1..w - 1])
            .zip(&src[2..])
        {
            *o = horiz(a, b, c);
        }
        row[0] = horiz(src[0], src[0], src[1]);
        row[w - 1] = horiz(src[w - 2], src[w - 1], src[w - 1]);
    }
}

/// Fills background regions (4-connected) that do not touch the image
/// border, by union-find over the background runs of each row.
#[derive(Default)]
struct HoleFiller {
    /// (row, start, end) of every background run.
    runs: Vec<(u32, u32, u32)>,
    parent: Vec<u32>,
    /// Whether a run's set reaches the border (valid at roots).
    outside: Vec<bool>,
}

impl HoleFiller {
    fn fill(&mut self, img: &mut [u8], w: usize) {
        let h = img.len() / w;
        self.runs.clear();
        self.parent.clear();
        self.outside.clear();
        let mut prev = 0..0;
        for y in 0..h {
            let row = &img[y * w..][..w];
            let first = self.runs.len();
            let mut x = 0;
            while x < w {
                let start = skip_nonzero(row, x);
                if start == w {
                    break;
                }
                let end = next_nonzero(row, start);
                let id = self.runs.len() as u32;
                self.runs.push((y as u32, start as u32, end as u32));
                self.parent.push(id);
                self.outside
                    .push(y == 0 || y == h - 1 || start == 0 || end == w);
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

/// First index at or after `x` whose byte is zero, or `row.len()`.
fn skip_nonzero(row: &[u8], mut x: usize) -> usize {
    while x < row.len() && row[x] != 0 {
        x += 1;
    }
    x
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
