//! Per-frame rendering of both camera views: the arm's link capsules,
//! ray-cast with Lambert shading over the precomputed static scene, then the
//! camera's brightness drift and Gaussian sensor noise. The exact visible
//! silhouette of the arm comes out beside each frame.

use nalgebra::{Point3, Vector3};
use visroad_camera::GrayImage;

use super::footprint::{Footprint, TILE};
use super::noise::{NoiseTable, drift_gain};
use super::pinhole::Pinhole;
use super::scene::{StaticView, render_static};
use crate::config::{ArmConfig, Config, SimConfig};
use crate::kinematics::{Capsule, forward};

/// Paint brightness per link (base, upper arm, forearm, tool) relative to
/// `sim.arm_albedo`: off-white links, a greyer base and gripper.
pub(super) const LINK_TINT: [f32; 4] = [0.82, 1.0, 0.94, 0.7];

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

/// A grey level as the sensor reports it: radiance `g` times the drift
/// `gain` plus noise, clamped and rounded half up (like `round()` on the
/// non-negative value, without the libm call `round()` costs without SSE4.1).
#[inline]
fn sensor(g: f32, gain: f32, noise: f32) -> u8 {
    ((g * gain + noise).clamp(0.0, 255.0) + 0.5) as u8
}

/// Reusable per-view buffers, so rendering a sequence allocates nothing per frame.
#[derive(Default)]
pub struct Scratch {
    depth: Vec<f32>,
    shade: Vec<f32>,
    /// Sensor noise of the view and frame in `prepared`.
    noise: Vec<f32>,
    /// That frame without the arm (noise and drift applied).
    plate: Vec<u8>,
    /// Union of the rasterised capsules' screen boxes `(u0, u1, v0, v1)`.
    touched: Option<(usize, usize, usize, usize)>,
    /// (camera, frame) the buffers were prepared for by [`Renderer::prepare_view`].
    prepared: Option<(usize, u64)>,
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

    /// The part of rendering frame `frame` of camera `c` that does not
    /// depend on the arm: its sensor noise and cleared depth buffer. A
    /// simulated camera does it before its exposure instant, so that only
    /// the arm-dependent part lies between the timestamp and the frame.
    pub fn prepare_view(&self, c: usize, frame: u64, scratch: &mut Scratch) {
        let n = self.views[c].rays.len();
        scratch.depth.clear();
        scratch.depth.resize(n, f32::INFINITY);
        scratch.shade.resize(n, 0.0);
        scratch.noise.resize(n, 0.0);
        self.noise
            .stream(
                self.noise_seed,
                frame,
                c as u64,
                self.sim.noise_sigma as f32,
            )
            .fill(&mut scratch.noise);
        let gain = self.gain(c, frame);
        scratch.plate.clear();
        scratch.plate.extend(
            self.views[c].scene.grey[..n]
                .iter()
                .zip(&scratch.noise)
                .map(|(&g, &e)| sensor(g, gain, e)),
        );
        scratch.prepared = Some((c, frame));
    }

    /// Camera `c`'s brightness drift at frame `frame`.
    fn gain(&self, c: usize, frame: u64) -> f32 {
        let t_s = frame as f64 / self.sim.fps;
        drift_gain(self.sim.drift_amplitude, self.sim.drift_period_s, t_s, c) as f32
    }

    /// Renders camera `c` into `out` and its arm silhouette into `mask` (both
    /// `width * height` long). `caps = None` renders the empty scene.
    /// Prepares the view first unless [`prepare_view`](Self::prepare_view)
    /// already did for this camera and frame.
    pub fn render_view_into(
        &self,
        c: usize,
        caps: Option<&[Capsule; 4]>,
        frame: u64,
        out: &mut [u8],
        mask: &mut [u8],
        scratch: &mut Scratch,
    ) {
        let n = self.views[c].rays.len();
        assert!(
            out.len() == n && mask.len() == n,
            "buffers must match the camera size"
        );
        self.raster_arm(c, caps, frame, scratch);
        // The arm-free frame, then the arm's pixels, which lie in the boxes.
        out.copy_from_slice(&scratch.plate);
        mask.fill(0);
        self.composite(c, frame, scratch, out, |i| mask[i] = 255);
    }

    /// Camera `c`'s frame alone, as a simulated camera delivers it: the
    /// prepared plate becomes the frame, so after the exposure only the
    /// arm's pixels are written (the next [`prepare_view`](Self::prepare_view)
    /// allocates a new plate). Same pixels as [`render_view_into`](Self::render_view_into).
    pub fn render_view(
        &self,
        c: usize,
        caps: Option<&[Capsule; 4]>,
        frame: u64,
        scratch: &mut Scratch,
    ) -> Vec<u8> {
        self.raster_arm(c, caps, frame, scratch);
        let mut out = std::mem::take(&mut scratch.plate);
        self.composite(c, frame, scratch, &mut out, |_| {});
        out
    }

    /// Prepares the view unless done for this frame, then ray-casts the
    /// arm's capsules into the depth and shade buffers.
    fn raster_arm(&self, c: usize, caps: Option<&[Capsule; 4]>, frame: u64, scratch: &mut Scratch) {
        if scratch.prepared != Some((c, frame)) {
            self.prepare_view(c, frame, scratch);
        }
        scratch.prepared = None;
        scratch.touched = None;
        if let Some(caps) = caps {
            for (k, cap) in caps.iter().enumerate() {
                let albedo = self.sim.arm_albedo as f32 * LINK_TINT[k];
                self.raster_capsule(&self.views[c], cap, albedo, scratch);
            }
        }
    }

    /// Writes the arm's pixels into `out` (which holds the plate) and calls
    /// `on_arm` with each one's index.
    fn composite(
        &self,
        c: usize,
        frame: u64,
        scratch: &Scratch,
        out: &mut [u8],
        mut on_arm: impl FnMut(usize),
    ) {
        let Some((u0, u1, v0, v1)) = scratch.touched else {
            return;
        };
        let view = &self.views[c];
        let gain = self.gain(c, frame);
        let w = view.cam.width as usize;
        for v in v0..v1 {
            let (a, b) = (v * w + u0, v * w + u1);
            let row = out[a..b]
                .iter_mut()
                .zip(&scratch.depth[a..b])
                .zip(&view.scene.depth[a..b])
                .zip(scratch.shade[a..b].iter().zip(&scratch.noise[a..b]));
            for (k, (((o, &arm), &scene), (&shade, &noise))) in row.enumerate() {
                if arm < scene {
                    on_arm(a + k);
                    *o = sensor(shade, gain, noise);
                }
            }
        }
    }

    /// Ray-casts one capsule over the tiles of its screen footprint into
    /// the depth/shade buffers.
    fn raster_capsule(&self, view: &View, cap: &Capsule, albedo: f32, scratch: &mut Scratch) {
        let cam = &view.cam;
        let Some(footprint) = Footprint::of(cam, cap) else {
            return;
        };
        let (u0, u1, v0, v1) = footprint.bounds;
        scratch.touched = Some(match scratch.touched {
            None => (u0, u1, v0, v1),
            Some((a0, a1, b0, b1)) => (a0.min(u0), a1.max(u1), b0.min(v0), b1.max(v1)),
        });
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
        // Each pixel's result depends only on its own ray and depth, so the
        // tile order gives the same buffers as a row-major scan.
        for tv in (v0..v1).step_by(TILE) {
            for tu in (u0..u1).step_by(TILE) {
                if !footprint.may_cover_tile(tu, tv) {
                    continue;
                }
                for v in tv..(tv + TILE).min(v1) {
                    let row = v * w;
                    for u in tu..(tu + TILE).min(u1) {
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
    }
}

#[inline]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_frame_same_pixels_other_frames_other_noise() {
        let cfg = Config::embedded().unwrap();
        let r = Renderer::new(&cfg);
        let q = cfg.arm.full_joints(&[10.0, 20.0, -30.0]);
        let a = r.render(&q, 5);
        assert_eq!(a, r.render(&q, 5));
        let b = r.render(&q, 6);
        assert_ne!(a.frames, b.frames, "noise must change from frame to frame");
        assert_eq!(a.masks, b.masks, "silhouettes do not depend on noise");
    }

    #[test]
    fn noise_has_the_configured_sigma() {
        let cfg = Config::embedded().unwrap();
        let r = Renderer::new(&cfg);
        // Two plates of the same instant's brightness differ only by noise:
        // their difference has variance 2 sigma² (clipping aside).
        let mut cfg_still = cfg.clone();
        cfg_still.sim.drift_amplitude = 0.0;
        let r_still = Renderer::new(&cfg_still);
        let (a, b) = (r_still.background(0, 1), r_still.background(0, 2));
        let diffs: Vec<f64> = a
            .pixels()
            .iter()
            .zip(b.pixels())
            .filter(|(x, y)| (10..245).contains(*x) && (10..245).contains(*y))
            .map(|(&x, &y)| x as f64 - y as f64)
            .collect();
        let var = diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64;
        let sigma = (var / 2.0).sqrt();
        assert!(
            (sigma - cfg.sim.noise_sigma).abs() < 0.15,
            "measured sigma {sigma}"
        );
        // Drift changes the global brightness over time.
        let mean = |img: &GrayImage| {
            img.pixels().iter().map(|&p| p as f64).sum::<f64>() / img.pixels().len() as f64
        };
        let quarter = (cfg.sim.drift_period_s * cfg.sim.fps / 4.0) as u64;
        let m0 = mean(&r.background(0, 0));
        let m1 = mean(&r.background(0, quarter));
        assert!(
            (m0 - m1).abs() > 1.0,
            "drift should move the mean: {m0} vs {m1}"
        );
    }

    #[test]
    fn arm_is_in_front_of_the_background_and_masks_are_binary() {
        let cfg = Config::embedded().unwrap();
        let r = Renderer::new(&cfg);
        let pair = r.render(&cfg.arm.full_joints(&[0.0, 0.0, 0.0]), 0);
        for m in &pair.masks {
            assert!(m.pixels().iter().all(|&p| p == 0 || p == 255));
            // READY pose: the column of the image centre, just above the base, is arm.
            let (w, h) = (m.width() as usize, m.height() as usize);
            let (u, v, _) = r.camera(0).project(&Point3::new(0.0, 0.0, 0.2));
            assert_eq!(m.pixels()[v as usize * w + u as usize], 255, "{w}x{h}");
        }
    }

    #[test]
    fn obstacles_occlude_the_arm() {
        let mut cfg = Config::embedded().unwrap();
        let q = cfg.arm.full_joints(&[0.0, 0.0, 0.0]);
        let free = Renderer::new(&cfg).render(&q, 0);
        // A box between the front camera and the arm's base.
        cfg.sim.obstacles.push(crate::config::BoxObstacle {
            min_m: [0.6, -0.3, 0.0],
            max_m: [0.9, 0.3, 0.4],
            albedo: 90.0,
        });
        let blocked = Renderer::new(&cfg).render(&q, 0);
        let cover = |m: &GrayImage| m.nonzero_fraction();
        assert!(cover(&blocked.masks[0]) < cover(&free.masks[0]) * 0.9);
        assert_ne!(blocked.frames[0], free.frames[0]);
    }
}
