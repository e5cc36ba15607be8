//! Area-averaged downscaling of full-size silhouettes (640x480) to the
//! planner's cells (220x165), for node silhouettes and obstacle masks.
//!
//! Stand-in until the vision front end's downscaler is on main; the lead
//! replaces [`area_average`] by it at merge.

use visroad_camera::GrayImage;

use super::mask::{MaskError, PackedMask};

/// Mean of the source pixels each of the `dw x dh` cells covers, fractional
/// pixels weighted by the covered area, in the source's grey levels.
pub fn area_average(src: &GrayImage, dw: u32, dh: u32) -> Vec<f32> {
    let (sw, sh) = (src.width() as usize, src.height() as usize);
    let cols = spans(sw, dw as usize);
    let rows = spans(sh, dh as usize);
    let px = src.pixels();
    let mut horiz = vec![0f32; sh * dw as usize];
    for y in 0..sh {
        let line = &px[y * sw..(y + 1) * sw];
        for (u, span) in cols.iter().enumerate() {
            horiz[y * dw as usize + u] = span.iter().map(|&(i, w)| line[i] as f32 * w).sum();
        }
    }
    let mut out = vec![0f32; (dw * dh) as usize];
    for (v, span) in rows.iter().enumerate() {
        for u in 0..dw as usize {
            out[v * dw as usize + u] = span
                .iter()
                .map(|&(i, w)| horiz[i * dw as usize + u] * w)
                .sum();
        }
    }
    out
}

/// For each of `dst` cells over `src` pixels: (pixel, weight) pairs summing to 1.
fn spans(src: usize, dst: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = src as f64 / dst as f64;
    (0..dst)
        .map(|c| {
            let (lo, hi) = (c as f64 * scale, (c + 1) as f64 * scale);
            (lo.floor() as usize..(hi.ceil() as usize).min(src))
                .map(|i| {
                    let cover = (hi.min(i as f64 + 1.0) - lo.max(i as f64)).max(0.0);
                    (i, (cover / scale) as f32)
                })
                .collect()
        })
        .collect()
}

/// A 0/255 silhouette as `dw x dh` cells, a cell set where more than
/// `min_coverage` (0..1) of its area is silhouette. `0.0` keeps every cell
/// the silhouette touches (conservative, for obstacles).
pub fn silhouette_cells(
    mask: &GrayImage,
    dw: u32,
    dh: u32,
    min_coverage: f32,
) -> Result<PackedMask, MaskError> {
    let avg = area_average(mask, dw, dh);
    let limit = min_coverage * 255.0;
    // Weights are rounded: an untouched cell sums to exactly 0, a touched one well above.
    let eps = 1e-3;
    PackedMask::from_fn(dw, dh, |x, y| avg[(y * dw + x) as usize] > limit + eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_preserve_area_and_mean() {
        let mut img = GrayImage::new(640, 480);
        for (i, p) in img.pixels_mut().iter_mut().enumerate() {
            *p = (i % 251) as u8;
        }
        let avg = area_average(&img, 220, 165);
        let mean_src = img.pixels().iter().map(|&p| p as f64).sum::<f64>() / (640.0 * 480.0);
        let mean_dst = avg.iter().map(|&p| p as f64).sum::<f64>() / (220.0 * 165.0);
        assert!(
            (mean_src - mean_dst).abs() < 0.01,
            "{mean_src} vs {mean_dst}"
        );
        for s in spans(640, 220) {
            assert!((s.iter().map(|x| x.1).sum::<f32>() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn coverage_threshold_decides_partial_cells() {
        // One full-resolution pixel lit: touches one cell, covers a ninth of it.
        let mut img = GrayImage::new(640, 480);
        img.pixels_mut()[100 * 640 + 300] = 255;
        assert_eq!(silhouette_cells(&img, 220, 165, 0.0).unwrap().count(), 1);
        assert_eq!(silhouette_cells(&img, 220, 165, 0.5).unwrap().count(), 0);
        let full = GrayImage::from_vec(640, 480, vec![255; 640 * 480]).unwrap();
        assert_eq!(
            silhouette_cells(&full, 220, 165, 0.5).unwrap().count(),
            220 * 165
        );
    }
}
