//! Where the arm's shadow can fall in a camera's image: the static scene's
//! lit pixels in square tiles, each with the cone of directions from the
//! point light to its surface points. A capsule's shadow test rejects a
//! pixel when the light ray from its surface point passes outside the
//! capsule's bounding sphere; that ray lies on the ray from the light
//! towards the point, so a whole tile whose cone stays farther from the
//! sphere's direction than the sphere's angular radius can be rejected at
//! once. The shadow covers a small part of the image, and without this every
//! pixel of every frame was tested against every link.

/// Side of the square tiles.
pub const SIDE: usize = 16;

/// Slack added to each tile's cone (radians), far above the rounding of
/// the per-pixel test in `f32`, so that no pixel that test would shade is
/// ever culled.
const SLACK_RAD: f64 = 1e-3;

/// One tile: its pixel bounds and the cone of its lit points' directions
/// from the light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tile {
    /// Pixel bounds `[u0, u1) x [v0, v1)`.
    pub bounds: (usize, usize, usize, usize),
    axis: [f64; 3],
    /// Half-angle of the cone (radians), slack included.
    half: f64,
}

/// A sphere seen from the light: its direction and angular radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Caster {
    dir: [f64; 3],
    /// `None` when the light lies within the sphere: every tile may be shaded.
    angle: Option<f64>,
}

impl Caster {
    /// A sphere of radius `reach` at `centre`, seen from `light` (same frame).
    pub fn new(centre: [f32; 3], reach: f32, light: [f32; 3]) -> Self {
        let w = sub64(centre, light);
        let d = norm(w);
        let reach = f64::from(reach);
        Self {
            dir: w.map(|x| x / d),
            angle: (d > reach).then(|| (reach / d).asin()),
        }
    }
}

impl Tile {
    /// Whether the light ray of some point in the tile may pass within the caster's sphere.
    pub fn may_be_shaded_by(&self, c: &Caster) -> bool {
        let Some(angle) = c.angle else {
            return true;
        };
        let reach = angle + self.half;
        reach >= std::f64::consts::PI || dot64(self.axis, c.dir) >= reach.cos()
    }
}

/// The tiles of one view that hold a lit surface point. `lit(i)` says
/// whether pixel `i` is one the shadow pass tests, and `point(i)` is its
/// surface point; all coordinates relative to the camera.
pub fn tiles(
    width: usize,
    height: usize,
    light: [f32; 3],
    lit: impl Fn(usize) -> bool,
    point: impl Fn(usize) -> [f32; 3],
) -> Vec<Tile> {
    let mut out = Vec::new();
    let mut dirs = Vec::with_capacity(SIDE * SIDE);
    for v0 in (0..height).step_by(SIDE) {
        for u0 in (0..width).step_by(SIDE) {
            let (u1, v1) = ((u0 + SIDE).min(width), (v0 + SIDE).min(height));
            dirs.clear();
            for v in v0..v1 {
                for i in v * width + u0..v * width + u1 {
                    if lit(i) {
                        let d = sub64(point(i), light);
                        let n = norm(d);
                        dirs.push(d.map(|x| x / n));
                    }
                }
            }
            if dirs.is_empty() {
                continue;
            }
            let sum = dirs.iter().fold([0.0; 3], |s, d| add64(s, *d));
            let n = norm(sum);
            let axis = sum.map(|x| x / n);
            let half = dirs
                .iter()
                .map(|d| dot64(*d, axis).clamp(-1.0, 1.0).acos())
                .fold(0.0, f64::max);
            out.push(Tile {
                bounds: (u0, u1, v0, v1),
                axis,
                half: half + SLACK_RAD,
            });
        }
    }
    out
}

fn sub64(a: [f32; 3], b: [f32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| f64::from(a[k]) - f64::from(b[k]))
}

fn add64(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot64(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot64(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tile_is_kept_exactly_when_its_cone_meets_the_sphere_seen_from_the_light() {
        // A floor at z = 0 seen from above, the light at height 2.
        let (w, h) = (64, 48);
        let light = [0.0, 0.0, 2.0];
        let point = |i: usize| {
            [
                (i % w) as f32 * 0.05 - 1.6,
                (i / w) as f32 * 0.05 - 1.2,
                0.0,
            ]
        };
        let t = tiles(w, h, light, |_| true, point);
        assert_eq!(t.len(), 4 * 3);
        // A small sphere halfway down above the point (0, 0) shades the
        // tile holding that point and no tile far from it.
        let c = Caster::new([0.0, 0.0, 1.0], 0.05, light);
        let kept: Vec<_> = t.iter().filter(|t| t.may_be_shaded_by(&c)).collect();
        assert!(
            !kept.is_empty() && kept.len() <= 4,
            "{} tiles kept",
            kept.len()
        );
        let at = |u: usize, v: usize| t.iter().find(|t| t.bounds == (u, u + 16, v, v + 16));
        assert!(at(32, 16).unwrap().may_be_shaded_by(&c));
        assert!(!at(0, 0).unwrap().may_be_shaded_by(&c));
        // A sphere around the light shades everything; unlit tiles are gone.
        assert!(
            t.iter()
                .all(|t| t.may_be_shaded_by(&Caster::new(light, 0.1, light)))
        );
        assert!(tiles(w, h, light, |i| i % w < 16, point).len() == 3);
    }
}
