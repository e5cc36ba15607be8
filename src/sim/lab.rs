//! The `lab` scene preset: a cluttered colour lab lit by one point light.
//!
//! Built to be at least as hard as a real workstation for background
//! subtraction, and no harder than it must be:
//! - the walls are painted and covered with posters, shelves and notes in
//!   colours whose gray level mostly lies within ViBe's radius R of the
//!   arm's own (the luma of each is kept in the arm's range) but whose hue
//!   is far from the arm's neutral gray: invisible in gray, plain in colour;
//! - a whiteboard and a gray cabinet have the arm's own colour: real
//!   camouflage, which no per-pixel colour test can see through;
//! - the floor is a warm wooden one with planks and grain, and boxes stand
//!   by the walls;
//! - the light is a point above and between the cameras, so the arm casts
//!   soft shadows on the floor and the walls behind it.
//!
//! Surfaces are described by their colour under full light (0..255 per
//! channel); the renderer lights them.

use nalgebra::{Point3, Vector3};

use super::scene::{lattice, value_noise};
use crate::config::BoxObstacle;

/// The point light, world coordinates (m): above, between the two cameras.
pub const LIGHT_POS: [f64; 3] = [1.4, -1.4, 2.4];
/// Radius of the light (m): sets the width of the penumbra.
pub const LIGHT_RADIUS: f64 = 0.06;
/// Distance (m) at which the point light gives full light; nearer is
/// brighter, farther darker, by the inverse square.
pub const LIGHT_REACH: f64 = 3.0;

/// A lab surface: its colour under full light and its normal.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    pub rgb: [f32; 3],
    pub normal: Vector3<f64>,
}

/// Boxes standing in the lab, away from the arm's reach, with their colours.
pub const CLUTTER: [(BoxObstacle, [f32; 3]); 4] = [
    // A cardboard box in the front camera's view, by the back wall.
    (
        BoxObstacle {
            min_m: [-1.15, 0.35, 0.0],
            max_m: [-0.85, 0.75, 0.35],
            albedo: 0.0,
            appear_s: None,
        },
        [196.0, 150.0, 104.0],
    ),
    // A gray filing cabinet: the arm's own colour.
    (
        BoxObstacle {
            min_m: [-1.2, -0.95, 0.0],
            max_m: [-0.95, -0.6, 0.75],
            albedo: 0.0,
            appear_s: None,
        },
        [188.0, 188.0, 184.0],
    ),
    // A blue crate in the side camera's view.
    (
        BoxObstacle {
            min_m: [0.55, 0.85, 0.0],
            max_m: [0.95, 1.2, 0.3],
            albedo: 0.0,
            appear_s: None,
        },
        [70.0, 120.0, 210.0],
    ),
    // A green tool chest on the side wall.
    (
        BoxObstacle {
            min_m: [-0.9, 0.9, 0.0],
            max_m: [-0.45, 1.2, 0.5],
            albedo: 0.0,
            appear_s: None,
        },
        [90.0, 170.0, 100.0],
    ),
];

/// The floor at (x, y): wooden planks 0.18 m wide along x, each its own
/// shade, with grain.
pub fn floor(x: f64, y: f64) -> Surface {
    let plank = (y / 0.18).floor();
    let seam = (y - plank * 0.18).min((plank + 1.0) * 0.18 - y) < 0.004;
    let shade = 1.0 + 0.08 * lattice(plank as i64, 3, 41);
    let grain =
        0.06 * value_noise(x * 3.0, y * 40.0, 42) + 0.03 * value_noise(x * 30.0, y * 9.0, 43);
    let k = if seam { 0.6 } else { shade + grain } as f32;
    Surface {
        rgb: [176.0 * k, 124.0 * k, 80.0 * k],
        normal: Vector3::z(),
    }
}

/// Texture seeds of the wall the front camera faces and of the side one.
pub const WALL_SEEDS: [u64; 2] = [11, 23];

/// The wall whose plane coordinate is `s` (along the wall) and height `z`;
/// `seed` tells the two walls apart, `normal` points into the room.
pub fn wall(s: f64, z: f64, seed: u64, normal: Vector3<f64>) -> Surface {
    Surface {
        rgb: wall_colour(s, z, seed),
        normal,
    }
}

/// Painted wall with posters, shelves with binders, sticky notes and a
/// whiteboard; all but the whiteboard keep a hue far from gray.
fn wall_colour(s: f64, z: f64, seed: u64) -> [f32; 3] {
    let mottle = 1.0 + 0.04 * value_noise(s * 8.0, z * 8.0, seed) as f32;
    // Skirting board.
    if z < 0.08 {
        return [120.0, 90.0, 150.0].map(|v| v * mottle);
    }
    // The whiteboard: the arm's colour (camouflage), with faint writing.
    let start = if seed == WALL_SEEDS[0] { 0.55 } else { -1.05 };
    let (ws, wz) = (s - start, z - 0.9);
    if (0.0..0.55).contains(&ws) && (0.0..0.45).contains(&wz) {
        let ink = value_noise(s * 60.0, z * 20.0, seed + 9) > 0.75;
        return if ink {
            [60.0, 70.0, 160.0]
        } else {
            [206.0, 206.0, 200.0]
        };
    }
    // Posters on a 0.6 x 0.5 m grid, most cells filled: each a saturated
    // colour field with a second colour's blobs (luma 110..200).
    let (cs, cz) = ((s / 0.6).floor(), ((z - 0.15) / 0.5).floor());
    let (fs, fz) = (s - cs * 0.6, z - 0.15 - cz * 0.5);
    let cell = lattice(cs as i64, cz as i64, seed + 3);
    if cz >= 0.0 && cell > -0.5 && (0.04..0.54).contains(&fs) && (0.04..0.44).contains(&fz) {
        let a = PALETTE[((cell + 1.0) * 7.0) as usize % PALETTE.len()];
        let b = PALETTE[((cell + 1.0) * 13.0) as usize % PALETTE.len()];
        let blob = value_noise(s * 9.0, z * 9.0, seed + 5 + cs as u64) > 0.2;
        let c = if blob { b } else { a };
        return c.map(|v| v * mottle);
    }
    // Paint: a pale teal, as bright as the arm.
    let paint = [132.0, 186.0, 176.0];
    let streak = 1.0 + 0.05 * value_noise(s * 2.0, z * 30.0, seed + 7) as f32;
    paint.map(|v| v * mottle * streak)
}

/// Poster colours: each far from gray in hue, with a luma near the arm's.
const PALETTE: [[f32; 3]; 8] = [
    [230.0, 120.0, 60.0],
    [70.0, 170.0, 230.0],
    [220.0, 90.0, 150.0],
    [120.0, 200.0, 70.0],
    [240.0, 200.0, 40.0],
    [150.0, 110.0, 220.0],
    [60.0, 190.0, 150.0],
    [210.0, 70.0, 70.0],
];

/// The light's direction and distance from `p`, and its full-light share
/// there for a surface with `normal` (Lambert times inverse square).
pub fn direct_light(p: &Point3<f64>, normal: &Vector3<f64>) -> f64 {
    let to = Point3::from(LIGHT_POS) - p;
    let d = to.norm();
    let lambert = normal.dot(&(to / d)).max(0.0);
    lambert * (LIGHT_REACH / d).powi(2).min(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imageio::luma;

    fn lumas(rgb: [f32; 3]) -> f32 {
        luma(rgb[0] as u8, rgb[1] as u8, rgb[2] as u8) as f32
    }

    #[test]
    fn much_of_the_wall_is_at_the_arms_gray_level_in_another_hue() {
        let (mut near, mut far_hue, mut n) = (0, 0, 0);
        for i in 0..4000 {
            let (s, z) = (i as f64 * 0.0009 - 1.2, 0.1 + (i % 89) as f64 * 0.015);
            let c = wall_colour(s, z, 11);
            n += 1;
            // The arm's lit side is 150..225 gray; its luma under ambient
            // light at least 100.
            if (110.0..=210.0).contains(&lumas(c)) {
                near += 1;
                let l = lumas(c);
                let dist: f32 = c.iter().map(|v| (v - l).abs()).sum();
                far_hue += (dist > 60.0) as usize;
            }
        }
        assert!(
            near * 2 > n,
            "{near} of {n} wall samples near the arm's gray"
        );
        assert!(far_hue * 10 > near * 8, "{far_hue} of {near} differ in hue");
    }
}
