//! Where a link capsule can appear in a camera's image: a conservative
//! screen footprint, so the ray caster only tests pixels the capsule may
//! cover. Each end sphere's image lies within a disc around its projected
//! centre; the capsule is the convex hull of its end spheres and a
//! perspective projection keeps convex hulls, so its image lies in the hull
//! of the two discs, inside the stadium of the larger radius around the
//! projected axis. A thin link across the image fills a small part of its
//! bounding box, so whole tiles of the box away from the stadium are skipped.

use super::pinhole::Pinhole;
use crate::kinematics::Capsule;

/// Side of the square pixel tiles tested against the stadium.
pub const TILE: usize = 8;

/// A capsule's conservative image: pixel bounds and, when both ends are in
/// front of the camera, the stadium the image lies in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Pixel bounds `[u0, u1) x [v0, v1)`.
    pub bounds: (usize, usize, usize, usize),
    /// The projected axis's ends (image coordinates, pixel centres at
    /// `index + 0.5`) and the stadium's radius; `None` scans the bounds whole.
    stadium: Option<([f64; 2], [f64; 2], f64)>,
}

impl Footprint {
    /// The footprint of `cap` in `cam`, or `None` when it is entirely off
    /// screen or behind the camera.
    pub fn of(cam: &Pinhole, cap: &Capsule) -> Option<Self> {
        let (w, h) = (cam.width as f64, cam.height as f64);
        let mut ends = [[0.0; 2]; 2];
        let mut radius: f64 = 0.0;
        for (end, p) in ends.iter_mut().zip([cap.a, cap.b]) {
            let (u, v, z) = cam.project(&p);
            if z <= cap.radius * 1.5 {
                // An end is at or behind the camera plane: scan the whole image.
                return Some(Self {
                    bounds: (0, cam.width as usize, 0, cam.height as usize),
                    stadium: None,
                });
            }
            *end = [u, v];
            radius = radius.max(cap.radius * cam.focal / (z - cap.radius) * 1.25 + 2.0);
        }
        let [a, b] = ends;
        let u0 = (a[0].min(b[0]) - radius).max(0.0).floor();
        let v0 = (a[1].min(b[1]) - radius).max(0.0).floor();
        let u1 = (a[0].max(b[0]) + radius).min(w).ceil();
        let v1 = (a[1].max(b[1]) + radius).min(h).ceil();
        (u0 < u1 && v0 < v1).then_some(Self {
            bounds: (u0 as usize, u1 as usize, v0 as usize, v1 as usize),
            stadium: Some((a, b, radius)),
        })
    }

    /// Whether the capsule may cover a pixel of the tile whose first pixel
    /// is `(u, v)` (`TILE` pixels each way, clipped by the bounds or not:
    /// a larger tile only widens the test).
    pub fn may_cover_tile(&self, u: usize, v: usize) -> bool {
        let Some((a, b, radius)) = self.stadium else {
            return true;
        };
        // The tile's pixel centres lie within this distance of its centre.
        let half = (TILE - 1) as f64 / 2.0;
        let c = [u as f64 + 0.5 + half, v as f64 + 0.5 + half];
        let reach = radius + half * std::f64::consts::SQRT_2 + 1.0;
        distance_to_segment(c, a, b) <= reach
    }
}

/// Euclidean distance from `p` to the segment `ab`.
fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    d[0].hypot(d[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_to_a_segment_are_to_its_nearest_point() {
        let (a, b) = ([0.0, 0.0], [10.0, 0.0]);
        assert_eq!(distance_to_segment([5.0, 3.0], a, b), 3.0);
        assert_eq!(distance_to_segment([-3.0, 4.0], a, b), 5.0);
        assert_eq!(distance_to_segment([13.0, -4.0], a, b), 5.0);
        assert_eq!(distance_to_segment([1.0, 1.0], a, a), 2f64.sqrt());
    }

    #[test]
    fn tiles_far_from_a_thin_diagonal_link_are_skipped() {
        let f = Footprint {
            bounds: (0, 200, 0, 200),
            stadium: Some(([10.0, 10.0], [190.0, 190.0], 5.0)),
        };
        assert!(f.may_cover_tile(96, 96));
        assert!(!f.may_cover_tile(160, 16));
        assert!(!f.may_cover_tile(16, 160));
        let whole = Footprint { stadium: None, ..f };
        assert!(whole.may_cover_tile(160, 16));
    }
}
