//! The static part of a simulated view: floor, two walls and the configured
//! obstacle boxes, ray-cast once per camera into colour radiance (the
//! ambient part and the point light's part apart, so that a cast shadow can
//! take the latter away) and a depth image that every frame reuses.
//!
//! `studio` is a lab with a dark matte backdrop, as the report's setup: the
//! light grey arm stands out against it, while the panels, their seams,
//! mottling and the floor's tiles and grain still give background
//! subtraction texture to model (every background grey lies below 64, the
//! darkest shade of the arm above 90; `sim.arm_albedo`, `sim.ambient`).

use nalgebra::{Point3, Vector3};

use super::lab;
use super::pinhole::Pinhole;
use crate::config::{BoxObstacle, ScenePreset, SimConfig};

/// Wall planes: x = WALL_X (seen by the front camera), y = WALL_Y (by the side one).
const WALL_X: f64 = -1.2;
const WALL_Y: f64 = 1.2;
/// What a ray that hits nothing sees.
const FAR_GREY: f32 = 40.0;

/// Background radiance and depth (distance along the unit ray) per pixel.
pub struct StaticView {
    /// Radiance without the point light (all of it in `studio`).
    pub ambient: Vec<[f32; 3]>,
    /// The point light's share, which a cast shadow removes (zero in `studio`).
    pub direct: Vec<[f32; 3]>,
    pub depth: Vec<f32>,
}

/// Ray-casts the static scene for one camera.
pub fn render_static(cam: &Pinhole, sim: &SimConfig) -> StaticView {
    let n = cam.width as usize * cam.height as usize;
    let mut view = StaticView {
        ambient: Vec::with_capacity(n),
        direct: Vec::with_capacity(n),
        depth: Vec::with_capacity(n),
    };
    let light = Vector3::from(sim.light_dir).normalize();
    for v in 0..cam.height {
        for u in 0..cam.width {
            let d = cam.ray(u, v);
            let (t, ambient, direct) = match sim.scene {
                ScenePreset::Studio => {
                    let (t, g) = shade_static(&cam.origin, &d, sim, &light);
                    (t, [g; 3], [0.0; 3])
                }
                ScenePreset::Lab => shade_lab(&cam.origin, &d, sim),
            };
            view.ambient.push(ambient);
            view.direct.push(direct);
            view.depth.push(t as f32);
        }
    }
    view
}

/// The nearest lab surface along a ray, lit: (depth, ambient, direct).
fn shade_lab(o: &Point3<f64>, d: &Vector3<f64>, sim: &SimConfig) -> (f64, [f32; 3], [f32; 3]) {
    let mut best: Option<(f64, lab::Surface)> = None;
    let mut consider = |t: f64, s: lab::Surface| {
        if t > 1e-6 && best.as_ref().is_none_or(|b| t < b.0) {
            best = Some((t, s));
        }
    };
    if d.z < 0.0 {
        let t = -o.z / d.z;
        let p = o + d * t;
        consider(t, lab::floor(p.x, p.y));
    }
    if d.x < 0.0 {
        let t = (WALL_X - o.x) / d.x;
        let p = o + d * t;
        if p.z >= 0.0 {
            consider(t, lab::wall(p.y, p.z, lab::WALL_SEEDS[0], Vector3::x()));
        }
    }
    if d.y > 0.0 {
        let t = (WALL_Y - o.y) / d.y;
        let p = o + d * t;
        if p.z >= 0.0 {
            consider(t, lab::wall(p.x, p.z, lab::WALL_SEEDS[1], -Vector3::y()));
        }
    }
    let configured = sim.obstacles.iter().map(|b| (*b, [b.albedo as f32; 3]));
    for (b, rgb) in lab::CLUTTER.iter().copied().chain(configured) {
        if let Some((t, normal)) = ray_box(o, d, &b) {
            consider(t, lab::Surface { rgb, normal });
        }
    }
    let Some((t, s)) = best else {
        return (f64::INFINITY, [FAR_GREY; 3], [0.0; 3]);
    };
    let direct = lab::direct_light(&(o + d * t), &s.normal) as f32;
    let ambient = sim.ambient as f32;
    (
        t,
        s.rgb.map(|c| c * ambient),
        s.rgb.map(|c| c * (1.0 - ambient) * direct),
    )
}

fn shade_static(
    o: &Point3<f64>,
    d: &Vector3<f64>,
    sim: &SimConfig,
    light: &Vector3<f64>,
) -> (f64, f32) {
    let mut best = (f64::INFINITY, FAR_GREY);
    let mut consider = |t: f64, g: f32| {
        if t > 1e-6 && t < best.0 {
            best = (t, g);
        }
    };
    if d.z < 0.0 {
        let t = -o.z / d.z;
        let p = o + d * t;
        consider(t, floor_texture(p.x, p.y));
    }
    if d.x < 0.0 {
        let t = (WALL_X - o.x) / d.x;
        let p = o + d * t;
        if p.z >= 0.0 {
            consider(t, wall_texture(p.y, p.z, 11));
        }
    }
    if d.y > 0.0 {
        let t = (WALL_Y - o.y) / d.y;
        let p = o + d * t;
        if p.z >= 0.0 {
            consider(t, wall_texture(p.x, p.z, 23));
        }
    }
    for b in &sim.obstacles {
        if let Some((t, normal)) = ray_box(o, d, b) {
            let lambert = normal.dot(light).max(0.0);
            consider(
                t,
                (b.albedo * (sim.ambient + (1.0 - sim.ambient) * lambert)) as f32,
            );
        }
    }
    best
}

/// Nearest intersection of a ray with an axis-aligned box, and the face normal there.
pub fn ray_box(o: &Point3<f64>, d: &Vector3<f64>, b: &BoxObstacle) -> Option<(f64, Vector3<f64>)> {
    let mut t_near = f64::NEG_INFINITY;
    let mut t_far = f64::INFINITY;
    let mut axis = 0;
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k] < b.min_m[k] || o[k] > b.max_m[k] {
                return None;
            }
            continue;
        }
        let t0 = (b.min_m[k] - o[k]) / d[k];
        let t1 = (b.max_m[k] - o[k]) / d[k];
        let (lo, hi) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
        if lo > t_near {
            t_near = lo;
            axis = k;
        }
        t_far = t_far.min(hi);
    }
    if t_near > t_far || t_near <= 0.0 {
        return None;
    }
    let mut normal = Vector3::zeros();
    normal[axis] = -d[axis].signum();
    Some((t_near, normal))
}

/// Dark grey vinyl floor: tiles of 0.25 m in two close shades, with grain.
fn floor_texture(x: f64, y: f64) -> f32 {
    let tile = ((x / 0.25).floor() as i64 + (y / 0.25).floor() as i64).rem_euclid(2);
    let base = if tile == 0 { 40.0 } else { 54.0 };
    (base + 6.0 * value_noise(x * 12.0, y * 12.0, 5)) as f32
}

/// Walls: a dark matte backdrop of 0.45 x 0.35 m panels, each its own
/// shade, mottled, with darker seams between them.
fn wall_texture(s: f64, z: f64, seed: u64) -> f32 {
    const PANEL: (f64, f64) = (0.45, 0.35);
    const SEAM_M: f64 = 0.012;
    let (ps, pz) = ((s / PANEL.0).floor(), (z / PANEL.1).floor());
    let (fs, fz) = (s - ps * PANEL.0, z - pz * PANEL.1);
    if fs.min(PANEL.0 - fs) < SEAM_M || fz.min(PANEL.1 - fz) < SEAM_M {
        return 22.0;
    }
    let shade = 40.0 + 7.0 * lattice(ps as i64, pz as i64, seed + 2);
    let mottle =
        6.0 * value_noise(s * 6.0, z * 6.0, seed) + 3.0 * value_noise(s * 25.0, z * 25.0, seed + 1);
    (shade + mottle) as f32
}

/// Smooth lattice noise in [-1, 1].
pub(super) fn value_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(fx), smooth(fy));
    let h = |dx: i64, dy: i64| lattice(xi as i64 + dx, yi as i64 + dy, seed);
    let top = h(0, 0) + (h(1, 0) - h(0, 0)) * sx;
    let bottom = h(0, 1) + (h(1, 1) - h(0, 1)) * sx;
    top + (bottom - top) * sy
}

/// Hash noise in [-1, 1] per integer lattice point.
pub(super) fn lattice(x: i64, y: i64, seed: u64) -> f64 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_box_hits_the_near_face() {
        let b = BoxObstacle {
            min_m: [1.0, -0.5, -0.5],
            max_m: [2.0, 0.5, 0.5],
            albedo: 100.0,
            appear_s: None,
        };
        let (t, n) = ray_box(&Point3::origin(), &Vector3::x(), &b).unwrap();
        assert!((t - 1.0).abs() < 1e-12);
        assert_eq!(n, Vector3::new(-1.0, 0.0, 0.0));
        assert!(ray_box(&Point3::origin(), &-Vector3::x(), &b).is_none());
        assert!(ray_box(&Point3::origin(), &Vector3::y(), &b).is_none());
    }

    #[test]
    fn backdrop_is_textured_and_darker_than_the_arm() {
        let walls: Vec<f32> = (0..4000)
            .flat_map(|i| {
                let (s, z) = (i as f64 * 0.0013, (i % 97) as f64 * 0.011);
                [wall_texture(s, z, 11), wall_texture(s, z, 23)]
            })
            .collect();
        let floor: Vec<f32> = (0..4000)
            .map(|i| floor_texture(i as f64 * 0.0011 - 2.0, (i % 89) as f64 * 0.02 - 1.0))
            .collect();
        let lo = walls.iter().chain(&floor).cloned().fold(f32::MAX, f32::min);
        let hi = walls.iter().chain(&floor).cloned().fold(f32::MIN, f32::max);
        // Texture to model: seams, panel shades and tiles span 20+ levels.
        assert!(hi - lo > 30.0, "background range {lo}..{hi}");
        assert!(hi < 64.0, "brightest background grey {hi}");
        // The darkest arm shade (least lit, darkest link) clears it by a
        // margin above ViBe's R = 20 plus noise.
        let cfg = crate::config::Config::embedded().unwrap();
        let tint = super::super::render::LINK_TINT
            .iter()
            .fold(f32::MAX, |a, &t| a.min(t)) as f64;
        let darkest = cfg.sim.arm_albedo * cfg.sim.ambient * tint;
        assert!(
            darkest - hi as f64 > 25.0,
            "arm {darkest} vs background {hi}"
        );
        assert!((floor_texture(0.1, 0.1) - floor_texture(0.35, 0.1)).abs() > 6.0);
    }
}
