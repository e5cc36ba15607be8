//! Per-frame rendering of both camera views: the arm's link capsules,
//! ray-cast with Lambert shading over the precomputed static scene, then the
//! camera's brightness drift and Gaussian sensor noise. The exact visible
//! silhouette of the arm comes out beside each frame.

use nalgebra::{Point3, Vector3};
use visroad_camera::GrayImage;

use super::noise::{NoiseTable, drift_gain};
use super::pinhole::Pinhole;
use super::scene::{StaticView, render_static};
use crate::config::{ArmConfig, Config, SimConfig};
use crate::kinematics::{Capsule, forward};

/// Paint brightness per link (base, upper arm, forearm, tool) relative to `sim.arm_albedo`.
const LINK_TINT: [f32; 4] = [0.82, 1.0, 0.94, 0.55];

/// Both views of one instant, and the arm's silhouettes (0 or 255).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedPair {
    pub frames: [GrayImage; 2],
    pub masks: [GrayImage; 2],
}

struct View {
    cam: Pinhole,
    /// Unit ray per pixel, camera-origin relative, row-major.
    rays: Vec<[f32; 3]>,
    scene: StaticView,
}

/// Renders the configured scene from the configured cameras.
pub struct Renderer {
    arm: ArmConfig,
    sim: SimConfig,
    views: [View; 2],
    noise: NoiseTable,
    noise_seed: u64,
    light: [f32; 3],
}

/// Reusable per-view buffers, so rendering a sequence allocates nothing per frame.
#[derive(Default)]
pub struct Scratch {
    depth: Vec<f32>,
    shade: Vec<f32>,
}

impl Renderer {
    /// Precomputes rays and the static scene of both cameras (validated config).
    pub fn new(cfg: &Config) -> Self {
        let views = [0, 1].map(|i| {
            let cam = Pinhole::new(&cfg.cameras[i]);
            let mut rays = Vec::with_capacity(cam.width as usize * cam.height as usize);
            for v in 0..cam.height {
                for u in 0..cam.width {
                    let r = cam.ray(u, v);
                    rays.push([r.x as f32, r.y as f32, r.z as f32]);
                }
            }
            let scene = render_static(&cam, &cfg.sim);
            View { cam, rays, scene }
        });
        let l = Vector3::from(cfg.sim.light_dir).normalize();
        Self {
            arm: cfg.arm.clone(),
            sim: cfg.sim.clone(),
            views,
            noise: NoiseTable::new(),
            noise_seed: cfg.seeds.sim_noise,
            light: [l.x as f32, l.y as f32, l.z as f32],
        }
    }

    pub fn camera(&self, i: usize) -> &Pinhole {
        &self.views[i].cam
    }

    /// Renders both views with all joints at `q_deg`, as frame number
    /// `frame` of a sequence (which fixes its noise and drift).
    pub fn render(&self, q_deg: &[f64], frame: u64) -> RenderedPair {
        self.render_with(q_deg, frame, &mut Scratch::default())
    }

    /// [`Renderer::render`] reusing `scratch` between calls.
    pub fn render_with(&self, q_deg: &[f64], frame: u64, scratch: &mut Scratch) -> RenderedPair {
        let caps = forward(&self.arm, q_deg).capsules(&self.arm.radii_m);
        let [f0, f1] = [0, 1].map(|c| {
            let (w, h) = (self.views[c].cam.width, self.views[c].cam.height);
            let mut img = GrayImage::new(w, h);
            let mut mask = GrayImage::new(w, h);
            self.render_view_into(
                c,
                Some(&caps),
                frame,
                img.pixels_mut(),
                mask.pixels_mut(),
                scratch,
            );
            (img, mask)
        });
        RenderedPair {
            frames: [f0.0, f1.0],
            masks: [f0.1, f1.1],
        }
    }

    /// One arm-free frame of camera `c` (a background plate), with the noise of `frame`.
    pub fn background(&self, c: usize, frame: u64) -> GrayImage {
        let (w, h) = (self.views[c].cam.width, self.views[c].cam.height);
        let mut img = GrayImage::new(w, h);
        let mut mask = GrayImage::new(w, h);
        self.render_view_into(
            c,
            None,
            frame,
            img.pixels_mut(),
            mask.pixels_mut(),
            &mut Scratch::default(),
        );
        img
    }

    /// Renders camera `c` into `out` and its arm silhouette into `mask` (both
    /// `width * height` long). `caps = None` renders the empty scene.
    pub fn render_view_into(
        &self,
        c: usize,
        caps: Option<&[Capsule; 4]>,
        frame: u64,
        out: &mut [u8],
        mask: &mut [u8],
        scratch: &mut Scratch,
    ) {
        let view = &self.views[c];
        let n = view.rays.len();
        assert!(
            out.len() == n && mask.len() == n,
            "buffers must match the camera size"
        );
        scratch.depth.clear();
        scratch.depth.resize(n, f32::INFINITY);
        scratch.shade.resize(n, 0.0);
        if let Some(caps) = caps {
            for (k, cap) in caps.iter().enumerate() {
                self.raster_capsule(
                    view,
                    cap,
                    self.sim.arm_albedo as f32 * LINK_TINT[k],
                    scratch,
                );
            }
        }
        let t_s = frame as f64 / self.sim.fps;
        let gain = drift_gain(self.sim.drift_amplitude, self.sim.drift_period_s, t_s, c) as f32;
        let mut noise = self.noise.stream(
            self.noise_seed,
            frame,
            c as u64,
            self.sim.noise_sigma as f32,
        );
        let bg = &view.scene.grey[..n];
        let bg_depth = &view.scene.depth[..n];
        let depth = &scratch.depth[..n];
        let shade = &scratch.shade[..n];
        for i in 0..n {
            let arm = depth[i] < bg_depth[i];
            let g = if arm { shade[i] } else { bg[i] };
            mask[i] = if arm { 255 } else { 0 };
            out[i] = (g * gain + noise.sample()).round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Ray-casts one capsule over its screen bounding box into the depth/shade buffers.
    fn raster_capsule(&self, view: &View, cap: &Capsule, albedo: f32, scratch: &mut Scratch) {
        let cam = &view.cam;
        let Some((u0, u1, v0, v1)) = screen_bounds(cam, cap) else {
            return;
        };
        let rel = |p: &Point3<f64>| {
            let d = p - cam.origin;
            [d.x as f32, d.y as f32, d.z as f32]
        };
        let pa = rel(&cap.a);
        let pb = rel(&cap.b);
        let r = cap.radius as f32;
        let ba = sub(pb, pa);
        let oa = [-pa[0], -pa[1], -pa[2]];
        let ob = [-pb[0], -pb[1], -pb[2]];
        let baba = dot(ba, ba);
        let baoa = dot(ba, oa);
        let oaoa = dot(oa, oa);
        let obob = dot(ob, ob);
        let c_body = baba * oaoa - baoa * baoa - r * r * baba;
        let ambient = self.sim.ambient as f32;
        let w = cam.width as usize;
        for v in v0..v1 {
            let row = v * w;
            for u in u0..u1 {
                let i = row + u;
                let rd = view.rays[i];
                let bard = dot(ba, rd);
                let rdoa = dot(rd, oa);
                let a = baba - bard * bard;
                let b = baba * rdoa - baoa * bard;
                let h = b * b - a * c_body;
                if h < 0.0 {
                    continue;
                }
                let mut t = (-b - h.sqrt()) / a;
                let y = baoa + t * bard;
                let normal;
                if y > 0.0 && y < baba && a > 1e-12 {
                    if t >= scratch.depth[i] || t <= 0.0 {
                        continue;
                    }
                    let k = y / baba;
                    normal = [
                        (oa[0] + t * rd[0] - ba[0] * k) / r,
                        (oa[1] + t * rd[1] - ba[1] * k) / r,
                        (oa[2] + t * rd[2] - ba[2] * k) / r,
                    ];
                } else {
                    // End caps: the sphere at whichever end the body test fell beyond.
                    let (oc, ococ) = if y <= 0.0 { (oa, oaoa) } else { (ob, obob) };
                    let bc = dot(rd, oc);
                    let hc = bc * bc - (ococ - r * r);
                    if hc <= 0.0 {
                        continue;
                    }
                    t = -bc - hc.sqrt();
                    if t >= scratch.depth[i] || t <= 0.0 {
                        continue;
                    }
                    normal = [
                        (oc[0] + t * rd[0]) / r,
                        (oc[1] + t * rd[1]) / r,
                        (oc[2] + t * rd[2]) / r,
                    ];
                }
                let lambert = dot(normal, self.light).max(0.0);
                scratch.depth[i] = t;
                scratch.shade[i] = albedo * (ambient + (1.0 - ambient) * lambert);
            }
        }
    }
}

/// Conservative pixel bounds `[u0, u1) x [v0, v1)` of a capsule's image, or
/// `None` when it is entirely off screen or behind the camera.
fn screen_bounds(cam: &Pinhole, cap: &Capsule) -> Option<(usize, usize, usize, usize)> {
    let (w, h) = (cam.width as f64, cam.height as f64);
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in [cap.a, cap.b] {
        let (u, v, z) = cam.project(&p);
        if z <= cap.radius * 1.5 {
            // An end is at or behind the camera plane: scan the whole image.
            return Some((0, cam.width as usize, 0, cam.height as usize));
        }
        let rpx = cap.radius * cam.focal / (z - cap.radius) * 1.25 + 2.0;
        lo = [lo[0].min(u - rpx), lo[1].min(v - rpx)];
        hi = [hi[0].max(u + rpx), hi[1].max(v + rpx)];
    }
    let u0 = lo[0].max(0.0).floor();
    let v0 = lo[1].max(0.0).floor();
    let u1 = hi[0].min(w).ceil();
    let v1 = hi[1].min(h).ceil();
    (u0 < u1 && v0 < v1).then_some((u0 as usize, u1 as usize, v0 as usize, v1 as usize))
}

#[inline]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
