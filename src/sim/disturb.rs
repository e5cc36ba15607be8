//! `sim.disturb`: a live simulated camera knocked sideways by a few pixels
//! or covered by a hand for a window of seconds, so that the
//! daemon's reaction to a disturbed view can be tested end to end. Applied
//! to the rendered RGB frame, after the scene and its noise.

use crate::config::{Disturbance, DisturbanceKind};

/// A hand over the lens: dark and a little warm (R, G, B).
const COVER_RGB: [u8; 3] = [22, 14, 10];

/// Applies the first of `disturb` that holds for camera `cam` at `t_s` to
/// its frame `rgb` (`width` pixels a row, RGB); frame `frame` fixes the
/// cover's noise.
pub fn apply(
    disturb: &[Disturbance],
    cam: usize,
    t_s: f64,
    frame: u64,
    width: usize,
    rgb: &mut [u8],
) {
    let Some(d) = disturb.iter().find(|d| d.covers(cam, t_s)) else {
        return;
    };
    match d.kind {
        DisturbanceKind::Shift => shift(rgb, width, d.px),
        DisturbanceKind::Cover => cover(rgb, frame),
    }
}

/// Moves each row `px` pixels to the right (left when negative); the
/// pixels uncovered at the edge repeat the row's edge pixel, as a lens
/// would show more of the same wall.
fn shift(rgb: &mut [u8], width: usize, px: i32) {
    let n = (px.unsigned_abs() as usize).min(width);
    if n == 0 || width == 0 {
        return;
    }
    for row in rgb.chunks_exact_mut(3 * width) {
        if px > 0 {
            row.copy_within(..3 * (width - n), 3 * n);
            let edge = [row[3 * n], row[3 * n + 1], row[3 * n + 2]];
            for p in row[..3 * n].chunks_exact_mut(3) {
                p.copy_from_slice(&edge);
            }
        } else {
            row.copy_within(3 * n.., 0);
            let e = 3 * (width - n - 1);
            let edge = [row[e], row[e + 1], row[e + 2]];
            for p in row[3 * (width - n)..].chunks_exact_mut(3) {
                p.copy_from_slice(&edge);
            }
        }
    }
}

/// A dark frame with a little noise of its own (a small hash of the pixel
/// and the frame number: deterministic, no generator state).
fn cover(rgb: &mut [u8], frame: u64) {
    for (i, v) in rgb.iter_mut().enumerate() {
        let h = (i as u64 ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .wrapping_mul(0xBF58_476D_1CE4_E5B9);
        *v = COVER_RGB[i % 3] + (h >> 62) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(kind: DisturbanceKind, px: i32) -> Disturbance {
        Disturbance {
            camera: 1,
            kind,
            from_s: 1.0,
            to_s: 2.0,
            px,
        }
    }

    /// A 3x2 frame whose pixels are (k, k, k) for k = 1..=6.
    fn frame() -> Vec<u8> {
        (1..=6u8).flat_map(|k| [k, k, k]).collect()
    }

    #[test]
    fn a_shift_moves_the_rows_and_repeats_the_edge() {
        let d = [window(DisturbanceKind::Shift, 1)];
        let mut f = frame();
        apply(&d, 1, 1.5, 0, 3, &mut f);
        let first: Vec<u8> = f.iter().step_by(3).copied().collect();
        assert_eq!(first, [1, 1, 2, 4, 4, 5]);
        let mut f = frame();
        apply(&[window(DisturbanceKind::Shift, -2)], 1, 1.0, 0, 3, &mut f);
        let first: Vec<u8> = f.iter().step_by(3).copied().collect();
        assert_eq!(first, [3, 3, 3, 6, 6, 6]);
    }

    #[test]
    fn outside_its_window_or_camera_nothing_changes() {
        let d = [window(DisturbanceKind::Cover, 0)];
        for (cam, t) in [(1, 0.99), (1, 2.0), (0, 1.5)] {
            let mut f = frame();
            apply(&d, cam, t, 0, 3, &mut f);
            assert_eq!(f, frame(), "camera {cam} at {t} s");
        }
    }

    #[test]
    fn a_cover_is_dark_warm_and_noisy() {
        let mut f = vec![200; 3 * 64];
        apply(&[window(DisturbanceKind::Cover, 0)], 1, 1.2, 5, 64, &mut f);
        for p in f.chunks_exact(3) {
            assert!(
                (22..26).contains(&p[0]) && (10..14).contains(&p[2]),
                "{p:?}"
            );
        }
        let distinct: std::collections::HashSet<u8> = f.iter().step_by(3).copied().collect();
        assert!(distinct.len() > 1, "noisy");
    }
}
