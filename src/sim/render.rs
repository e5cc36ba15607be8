//! Per-frame rendering of both camera views: the arm's link capsules,
//! ray-cast with Lambert shading over the precomputed static scene, then the
//! camera's brightness drift, the light level and sensor noise. The exact
//! visible silhouette of the arm comes out beside each frame.
//!
//! In the `lab` preset the light is a point: the arm is shaded towards it,
//! and casts a soft shadow (penumbra from the light's size) on everything
//! behind it; its edges are anti-aliased (each edge pixel mixes arm and
//! background by how much of it the arm covers, while the mask keeps the
//! pixels whose centre the arm covers); the noise is independent per
//! channel. The shadow is not in the mask: it is not the arm.

use nalgebra::{Point3, Vector3};
use visroad_camera::{GrayImage, RgbImage};

use super::footprint::{Footprint, TILE};
use super::lab;
use super::noise::{NoiseTable, drift_gain};
use super::pinhole::Pinhole;
use super::scene::{StaticView, render_static};
use super::shadow_tiles::{self, Caster, Tile};
use crate::config::{ArmConfig, Config, ScenePreset, SimConfig};
use crate::kinematics::{Capsule, forward};

/// Paint brightness per link (base, upper arm, forearm, tool) relative to
/// `sim.arm_albedo`: off-white links, a greyer base and gripper.
pub(super) const LINK_TINT: [f32; 4] = [0.82, 1.0, 0.94, 0.7];

/// The lab arm's paint colour: a slightly warm off-white (no real paint is
/// exactly neutral).
const LAB_PAINT: [f32; 3] = [1.0, 0.98, 0.95];

/// Both views of one instant, and the arm's silhouettes (0 or 255).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedPair {
    pub frames: [RgbImage; 2],
    pub masks: [GrayImage; 2],
}

struct View {
    cam: Pinhole,
    /// Unit ray per pixel, camera-origin relative, row-major.
    rays: Vec<[f32; 3]>,
    /// The static scene from each time on: the first from the start, one
    /// more per `appear_s` of a box.
    stages: Vec<Stage>,
    /// The point light relative to the camera (lab).
    light: [f32; 3],
}

/// One static scene of a view and when it starts.
struct Stage {
    /// Seconds (frame / `sim.fps`) from which the scene is shown.
    from_s: f64,
    scene: StaticView,
    /// Its lit pixels in tiles, for culling the shadow test (lab; else empty):
    /// a box that appears casts and receives light, so each scene has its own.
    shadow_tiles: Vec<Tile>,
}

/// Renders the configured scene from the configured cameras.
pub struct Renderer {
    arm: ArmConfig,
    sim: SimConfig,
    views: [View; 2],
    noise: NoiseTable,
    noise_seed: u64,
    light: [f32; 3],
    lab: bool,
}

/// The static scene of `cam` from the start (the boxes without an
/// `appear_s`) and from each time a box appears, earliest first.
fn staged_scenes(cam: &Pinhole, sim: &SimConfig) -> Vec<(f64, StaticView)> {
    let mut times: Vec<f64> = sim.obstacles.iter().filter_map(|b| b.appear_s).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let at = |t: f64| {
        let mut s = sim.clone();
        s.obstacles.retain(|b| b.appear_s.is_none_or(|a| a <= t));
        render_static(cam, &s)
    };
    std::iter::once((f64::NEG_INFINITY, at(f64::NEG_INFINITY)))
        .chain(times.into_iter().map(|t| (t, at(t))))
        .collect()
}

/// A grey level as the sensor reports it: radiance `g` times the drift
/// `gain` plus noise, clamped and rounded half up (like `round()` on the
/// non-negative value, without the libm call `round()` costs without SSE4.1).
#[inline]
fn sensor(g: f32, gain: f32, noise: f32) -> u8 {
    ((g * gain + noise).clamp(0.0, 255.0) + 0.5) as u8
}

/// Reusable per-view buffers, so rendering a sequence allocates nothing per frame.
#[derive(Default, Clone)]
pub struct Scratch {
    depth: Vec<f32>,
    shade: Vec<f32>,
    /// Share of each pixel the arm covers (lab: anti-aliased edges).
    cover: Vec<f32>,
    /// Sensor noise of the view and frame in `prepared` (one sample per
    /// pixel in studio, one per channel in the lab).
    noise: Vec<f32>,
    /// That frame without the arm (noise and drift applied), RGB.
    plate: Vec<u8>,
    /// Union of the rasterised capsules' screen boxes `(u0, u1, v0, v1)`.
    touched: Option<(usize, usize, usize, usize)>,
    /// (camera, frame) the buffers were prepared for by [`Renderer::prepare_view`].
    prepared: Option<(usize, u64)>,
    /// Which of the view's static scenes that frame shows.
    stage: usize,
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
            let l = Point3::from(lab::LIGHT_POS) - cam.origin;
            let light = [l.x as f32, l.y as f32, l.z as f32];
            let stages = staged_scenes(&cam, &cfg.sim)
                .into_iter()
                .map(|(from_s, scene)| {
                    let shadow_tiles = if cfg.sim.scene == ScenePreset::Lab {
                        shadow_tiles::tiles(
                            cam.width as usize,
                            cam.height as usize,
                            light,
                            |i| casts_onto(&scene, i),
                            |i| surface_point(&rays, &scene, i),
                        )
                    } else {
                        Vec::new()
                    };
                    Stage {
                        from_s,
                        scene,
                        shadow_tiles,
                    }
                })
                .collect();
            View {
                cam,
                rays,
                stages,
                light,
            }
        });
        let l = Vector3::from(cfg.sim.light_dir).normalize();
        Self {
            arm: cfg.arm.clone(),
            sim: cfg.sim.clone(),
            views,
            noise: NoiseTable::new(),
            noise_seed: cfg.seeds.sim_noise,
            light: [l.x as f32, l.y as f32, l.z as f32],
            lab: cfg.sim.scene == ScenePreset::Lab,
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
            let mut img = RgbImage::new(w, h);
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
    pub fn background(&self, c: usize, frame: u64) -> RgbImage {
        let (w, h) = (self.views[c].cam.width, self.views[c].cam.height);
        let mut img = RgbImage::new(w, h);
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
    /// depend on the arm: its sensor noise, cleared buffers and arm-free
    /// plate. A simulated camera does it before its exposure instant, so
    /// that only the arm-dependent part lies between the timestamp and the
    /// frame.
    pub fn prepare_view(&self, c: usize, frame: u64, scratch: &mut Scratch) {
        let view = &self.views[c];
        let n = view.rays.len();
        let nc = self.noise_channels();
        scratch.depth.clear();
        scratch.depth.resize(n, f32::INFINITY);
        scratch.shade.resize(n, 0.0);
        if self.lab {
            scratch.cover.clear();
            scratch.cover.resize(n, 0.0);
        }
        scratch.noise.resize(n * nc, 0.0);
        self.noise
            .stream(
                self.noise_seed,
                frame,
                c as u64,
                self.sim.noise_sigma as f32,
            )
            .fill(&mut scratch.noise);
        let gain = self.gain(c, frame);
        scratch.stage = self.stage(frame);
        let scene = &view.stages[scratch.stage].scene;
        expose(scene, gain, &scratch.noise, nc, &mut scratch.plate);
        scratch.prepared = Some((c, frame));
    }

    /// Camera `c`'s background plate as a dataset stores it: the arm-free
    /// view in the light of frame 0 (drift and light level at their start),
    /// with noise from a frame number no sequence uses.
    pub fn plate(&self, c: usize) -> RgbImage {
        let view = &self.views[c];
        let nc = self.noise_channels();
        let mut noise = vec![0.0; view.rays.len() * nc];
        let sigma = self.sim.noise_sigma as f32;
        self.noise
            .stream(self.noise_seed, u64::MAX - c as u64, c as u64, sigma)
            .fill(&mut noise);
        let mut px = Vec::new();
        let scene = &view.stages[self.stage(0)].scene;
        expose(scene, self.gain(c, 0), &noise, nc, &mut px);
        RgbImage::from_vec(view.cam.width, view.cam.height, px).expect("3 bytes per pixel")
    }

    /// Applies `sim.disturb` to camera `c`'s frame number `frame` (RGB),
    /// exposed `t_s` seconds after the camera started, as a live simulated
    /// camera delivers it.
    pub fn disturb(&self, c: usize, t_s: f64, frame: u64, rgb: &mut [u8]) {
        let width = self.views[c].cam.width as usize;
        super::disturb::apply(&self.sim.disturb, c, t_s, frame, width, rgb);
    }

    /// Which static scene frame `frame` shows: the last whose time has come.
    fn stage(&self, frame: u64) -> usize {
        let t_s = frame as f64 / self.sim.fps;
        self.views[0]
            .stages
            .iter()
            .rposition(|st| st.from_s <= t_s)
            .unwrap_or(0)
    }

    /// Noise samples per pixel: one in studio (gray frames as before), one
    /// per channel in the lab.
    fn noise_channels(&self) -> usize {
        if self.lab { 3 } else { 1 }
    }

    /// Camera `c`'s brightness at frame `frame`: its drift times the light level.
    fn gain(&self, c: usize, frame: u64) -> f32 {
        let t_s = frame as f64 / self.sim.fps;
        let drift = drift_gain(self.sim.drift_amplitude, self.sim.drift_period_s, t_s, c);
        (drift * self.sim.light_level(t_s)) as f32
    }

    /// Renders camera `c` into `out` (RGB) and its arm silhouette into
    /// `mask` (`width * height`). `caps = None` renders the empty scene.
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
            out.len() == 3 * n && mask.len() == n,
            "buffers must match the camera size"
        );
        self.raster_arm(c, caps, frame, scratch);
        // The arm-free frame, then the arm's pixels, which lie in the boxes.
        out.copy_from_slice(&scratch.plate);
        mask.fill(0);
        self.composite(c, frame, scratch, out, |i| mask[i] = 255);
    }

    /// Camera `c`'s frame alone (RGB), as a simulated camera delivers it:
    /// the prepared plate becomes the frame, so after the exposure only the
    /// arm's pixels (and in the lab its shadow's) are written (the next
    /// [`prepare_view`](Self::prepare_view) allocates a new plate). Same
    /// pixels as [`render_view_into`](Self::render_view_into).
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
    /// arm's capsules into the depth and shade buffers, and in the lab
    /// darkens the plate where their shadow falls.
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
            if self.lab {
                self.cast_shadows(&self.views[c], caps, self.gain(c, frame), scratch);
            }
        }
    }

    /// Re-exposes the plate's pixels whose light the capsules block: each
    /// loses the point light's share by how much of the light's disc the
    /// arm hides (a soft edge whose width grows with the distance from the
    /// arm to the surface).
    fn cast_shadows(&self, view: &View, caps: &[Capsule; 4], gain: f32, scratch: &mut Scratch) {
        let occluders = occluders(view, caps);
        let casters: Vec<Caster> = occluders.iter().map(|oc| oc.caster(view.light)).collect();
        let nc = self.noise_channels();
        let stage = &view.stages[scratch.stage];
        let scene = &stage.scene;
        let w = view.cam.width as usize;
        let mut near = Vec::with_capacity(occluders.len());
        for tile in &stage.shadow_tiles {
            // An occluder the tile's cone misses hides nothing from any of
            // its pixels: the per-pixel test would give 0 for each.
            near.clear();
            near.extend(
                occluders
                    .iter()
                    .zip(&casters)
                    .filter(|(_, c)| tile.may_be_shaded_by(c))
                    .map(|(oc, _)| oc),
            );
            if near.is_empty() {
                continue;
            }
            let (u0, u1, v0, v1) = tile.bounds;
            for v in v0..v1 {
                for i in v * w + u0..v * w + u1 {
                    if !casts_onto(scene, i) {
                        continue;
                    }
                    let p = surface_point(&view.rays, scene, i);
                    let occ = near
                        .iter()
                        .map(|oc| oc.occlusion(p, view.light))
                        .fold(0.0f32, f32::max);
                    if occ > 0.0 {
                        shade(scene, i, occ, gain, &scratch.noise, nc, &mut scratch.plate);
                    }
                }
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
        let nc = self.noise_channels();
        for v in v0..v1 {
            for i in v * w + u0..v * w + u1 {
                let hit = scratch.depth[i] < view.stages[scratch.stage].scene.depth[i];
                if hit {
                    on_arm(i);
                }
                if !self.lab {
                    if hit {
                        let px = sensor(scratch.shade[i], gain, scratch.noise[i]);
                        out[3 * i..3 * i + 3].fill(px);
                    }
                    continue;
                }
                // An edge pixel the arm misses but partly covers (its cover
                // was only kept where nothing is nearer).
                let cover = if hit || scratch.depth[i].is_infinite() {
                    scratch.cover[i]
                } else {
                    0.0
                };
                if cover <= 0.0 {
                    continue;
                }
                for ch in 0..3 {
                    let e = scratch.noise[i * nc + ch];
                    let arm = sensor(scratch.shade[i] * LAB_PAINT[ch], gain, e) as f32;
                    let bg = out[3 * i + ch] as f32;
                    out[3 * i + ch] = (bg + (arm - bg) * cover + 0.5) as u8;
                }
            }
        }
    }

    /// Ray-casts one capsule over the tiles of its screen footprint into
    /// the depth/shade buffers (and in the lab the coverage of its edge
    /// pixels, hit or not).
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
        let inv_focal = 1.0 / cam.focal as f32;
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
                        if self.lab {
                            let cover = edge_cover(
                                rd,
                                a,
                                b,
                                c_body + r * r * baba,
                                baba,
                                baoa,
                                bard,
                                oa,
                                ob,
                                r,
                                inv_focal,
                            );
                            if h < 0.0 {
                                // A near miss: the edge pixel is partly arm, if
                                // nothing of the arm or the scene is nearer.
                                if cover.0 > 0.0
                                    && scratch.depth[i].is_infinite()
                                    && cover.1 < view.stages[scratch.stage].scene.depth[i]
                                    && cover.0 > scratch.cover[i]
                                {
                                    scratch.cover[i] = cover.0;
                                    scratch.shade[i] = albedo * ambient;
                                }
                                continue;
                            }
                            if let Some((t, normal)) =
                                hit(rd, a, b, h, baba, baoa, bard, oa, ob, oaoa, obob, r)
                                && t < scratch.depth[i]
                            {
                                let p = [rd[0] * t, rd[1] * t, rd[2] * t];
                                let direct = point_light(p, normal, view.light);
                                scratch.depth[i] = t;
                                scratch.shade[i] = albedo * (ambient + (1.0 - ambient) * direct);
                                scratch.cover[i] = cover.0.max(0.5);
                            }
                            continue;
                        }
                        if h < 0.0 {
                            continue;
                        }
                        let Some((t, normal)) =
                            hit(rd, a, b, h, baba, baoa, bard, oa, ob, oaoa, obob, r)
                        else {
                            continue;
                        };
                        if t >= scratch.depth[i] {
                            continue;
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

/// Where the ray `rd` (unit, from the camera) enters the capsule, and the
/// surface normal there, given the body test's terms (`h` >= 0); `None`
/// when it passes the body's ends without meeting an end cap, or the hit
/// lies behind the camera.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn hit(
    rd: [f32; 3],
    a: f32,
    b: f32,
    h: f32,
    baba: f32,
    baoa: f32,
    bard: f32,
    oa: [f32; 3],
    ob: [f32; 3],
    oaoa: f32,
    obob: f32,
    r: f32,
) -> Option<(f32, [f32; 3])> {
    let ba = [oa[0] - ob[0], oa[1] - ob[1], oa[2] - ob[2]];
    let mut t = (-b - h.sqrt()) / a;
    let y = baoa + t * bard;
    if y > 0.0 && y < baba && a > 1e-12 {
        if t <= 0.0 {
            return None;
        }
        let k = y / baba;
        // ba here is b - a = oa - ob.
        return Some((
            t,
            [
                (oa[0] + t * rd[0] - ba[0] * k) / r,
                (oa[1] + t * rd[1] - ba[1] * k) / r,
                (oa[2] + t * rd[2] - ba[2] * k) / r,
            ],
        ));
    }
    // End caps: the sphere at whichever end the body test fell beyond.
    let (oc, ococ) = if y <= 0.0 { (oa, oaoa) } else { (ob, obob) };
    let bc = dot(rd, oc);
    let hc = bc * bc - (ococ - r * r);
    if hc <= 0.0 {
        return None;
    }
    t = -bc - hc.sqrt();
    if t <= 0.0 {
        return None;
    }
    Some((
        t,
        [
            (oc[0] + t * rd[0]) / r,
            (oc[1] + t * rd[1]) / r,
            (oc[2] + t * rd[2]) / r,
        ],
    ))
}

/// How much of the pixel of ray `rd` the capsule covers, from the ray's
/// closest distance to the capsule's axis segment in pixels at that depth
/// (a box filter one pixel wide), and that depth.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn edge_cover(
    rd: [f32; 3],
    a: f32,
    b: f32,
    c_line: f32,
    baba: f32,
    baoa: f32,
    bard: f32,
    oa: [f32; 3],
    ob: [f32; 3],
    r: f32,
    inv_focal: f32,
) -> (f32, f32) {
    // Squared distance to the axis line along the ray is (a t² + 2 b t + c) / baba.
    let t_line = if a > 1e-12 { -b / a } else { 0.0 };
    let y = baoa + t_line * bard;
    let (dist2, t) = if a > 1e-12 && y > 0.0 && y < baba {
        ((c_line - b * b / a) / baba, t_line)
    } else {
        let oc = if y <= 0.0 { oa } else { ob };
        let tc = -dot(rd, oc);
        (dot(oc, oc) - tc * tc, tc)
    };
    if t <= 0.0 {
        return (0.0, f32::INFINITY);
    }
    let pixel = t * inv_focal;
    let signed = (dist2.max(0.0).sqrt() - r) / pixel;
    ((0.5 - signed).clamp(0.0, 1.0), t)
}

/// The point light's share at point `p` (camera-relative) with unit
/// `normal`: Lambert times inverse square, as the static lab scene.
#[inline]
fn point_light(p: [f32; 3], normal: [f32; 3], light: [f32; 3]) -> f32 {
    let to = sub(light, p);
    let d = dot(to, to).sqrt();
    let lambert = (dot(normal, to) / d).max(0.0);
    let reach = lab::LIGHT_REACH as f32 / d;
    lambert * (reach * reach).min(1.5)
}

/// The capsules as shadow casters, relative to `view`'s camera.
fn occluders(view: &View, caps: &[Capsule; 4]) -> Vec<Occluder> {
    let o = view.cam.origin;
    let rel = |p: &Point3<f64>| {
        let d = p - o;
        [d.x as f32, d.y as f32, d.z as f32]
    };
    caps.iter()
        .map(|cap| Occluder::new(rel(&cap.a), rel(&cap.b), cap.radius as f32))
        .collect()
}

/// Re-exposes pixel `i` of `plate` with `occ` of the point light hidden
/// (`noise`: `nc` samples per pixel).
#[inline]
fn shade(
    scene: &StaticView,
    i: usize,
    occ: f32,
    gain: f32,
    noise: &[f32],
    nc: usize,
    plate: &mut [u8],
) {
    let (a, d) = (scene.ambient[i], scene.direct[i]);
    for ch in 0..3 {
        plate[3 * i + ch] = sensor(a[ch] + d[ch] * (1.0 - occ), gain, noise[i * nc + ch % nc]);
    }
}

/// Whether pixel `i` shows a surface the point light reaches, where the arm's shadow can fall.
#[inline]
fn casts_onto(scene: &StaticView, i: usize) -> bool {
    scene.depth[i].is_finite() && scene.direct[i] != [0.0; 3]
}

/// Pixel `i`'s surface point, camera-relative.
#[inline]
fn surface_point(rays: &[[f32; 3]], scene: &StaticView, i: usize) -> [f32; 3] {
    let (r, t) = (rays[i], scene.depth[i]);
    [r[0] * t, r[1] * t, r[2] * t]
}

/// One capsule as a shadow caster (camera-relative coordinates).
struct Occluder {
    a: [f32; 3],
    b: [f32; 3],
    r: f32,
    /// Bounding sphere of the capsule and the widest penumbra.
    centre: [f32; 3],
    reach2: f32,
}

impl Occluder {
    fn new(a: [f32; 3], b: [f32; 3], r: f32) -> Self {
        let centre = [
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            (a[2] + b[2]) / 2.0,
        ];
        let ab = sub(b, a);
        let reach = dot(ab, ab).sqrt() / 2.0 + r + lab::LIGHT_RADIUS as f32;
        Self {
            a,
            b,
            r,
            centre,
            reach2: reach * reach,
        }
    }

    /// Its bounding sphere as the shadow tiles see it from `light`.
    fn caster(&self, light: [f32; 3]) -> Caster {
        Caster::new(self.centre, self.reach2.sqrt(), light)
    }

    /// Share of the light's disc hidden from surface point `p` (0..1).
    #[inline]
    fn occlusion(&self, p: [f32; 3], light: [f32; 3]) -> f32 {
        let d1 = sub(light, p);
        let len2 = dot(d1, d1);
        // Cheap rejection: the light ray passes outside the bounding sphere.
        let v = sub(self.centre, p);
        let s = (dot(v, d1) / len2).clamp(0.0, 1.0);
        let q = sub(v, [d1[0] * s, d1[1] * s, d1[2] * s]);
        if dot(q, q) > self.reach2 {
            return 0.0;
        }
        let (s, dist) = segment_distance(p, d1, self.a, sub(self.b, self.a));
        // The penumbra's half-width where the ray passes the arm grows with
        // the distance from the surface (similar triangles with the light's disc).
        let half = (lab::LIGHT_RADIUS as f32 * s).max(0.003);
        ((self.r + half - dist) / (2.0 * half)).clamp(0.0, 1.0)
    }
}

/// Closest approach of segments p + s d1 and q + t d2 (s, t in [0, 1]):
/// (s, distance). Ericson, "Real-Time Collision Detection", 5.1.9.
fn segment_distance(p: [f32; 3], d1: [f32; 3], q: [f32; 3], d2: [f32; 3]) -> (f32, f32) {
    let rr = sub(p, q);
    let (a, e, f) = (dot(d1, d1), dot(d2, d2), dot(d2, rr));
    let c = dot(d1, rr);
    let b = dot(d1, d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1e-12 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = if e > 1e-12 { (b * s + f) / e } else { 0.0 };
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    let c1 = [p[0] + d1[0] * s, p[1] + d1[1] * s, p[2] + d1[2] * s];
    let c2 = [q[0] + d2[0] * t, q[1] + d2[1] * t, q[2] + d2[2] * t];
    let d = sub(c1, c2);
    (s, dot(d, d).sqrt())
}

/// The static scene's radiance as the sensor reports it into `out` (RGB):
/// `gain` times radiance plus `noise` (`nc` samples per pixel).
fn expose(scene: &StaticView, gain: f32, noise: &[f32], nc: usize, out: &mut Vec<u8>) {
    out.clear();
    out.reserve(3 * scene.depth.len());
    for (i, (a, d)) in scene.ambient.iter().zip(&scene.direct).enumerate() {
        for ch in 0..3 {
            out.push(sensor(a[ch] + d[ch], gain, noise[i * nc + ch % nc]));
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
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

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
        let mean = |img: &RgbImage| {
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
            appear_s: None,
        });
        let blocked = Renderer::new(&cfg).render(&q, 0);
        let cover = |m: &GrayImage| m.nonzero_fraction();
        assert!(cover(&blocked.masks[0]) < cover(&free.masks[0]) * 0.9);
        assert_ne!(blocked.frames[0], free.frames[0]);
    }

    #[test]
    fn a_box_with_appear_s_is_in_both_views_from_then_on() {
        let mut cfg = Config::embedded().unwrap();
        let q = cfg.arm.full_joints(&[0.0, 0.0, 0.0]);
        let free = Renderer::new(&cfg);
        cfg.sim.obstacles.push(crate::config::BoxObstacle {
            min_m: [0.6, -0.3, 0.0],
            max_m: [0.9, 0.3, 0.4],
            albedo: 90.0,
            appear_s: Some(0.5),
        });
        let dropped = Renderer::new(&cfg);
        let at = (0.5 * cfg.sim.fps).ceil() as u64;
        for frame in [0, at - 1] {
            assert_eq!(
                dropped.render(&q, frame),
                free.render(&q, frame),
                "frame {frame}"
            );
        }
        assert_eq!(dropped.plate(0), free.plate(0), "plates show the start");
        let later = [at, at + 3].map(|f| (dropped.render(&q, f), free.render(&q, f)));
        for (with, without) in &later {
            for c in 0..2 {
                assert_ne!(with.frames[c], without.frames[c], "camera {c}");
            }
        }
    }

    #[test]
    fn the_culled_shadow_is_the_shadow_of_every_pixel_against_every_link() {
        // A box that appears halfway: the later frames' scene has its own tiles.
        let mut cfg = lab();
        cfg.sim.obstacles.push(crate::config::BoxObstacle {
            min_m: [0.6, -0.3, 0.0],
            max_m: [0.9, 0.3, 0.4],
            albedo: 90.0,
            appear_s: Some(6.0 / cfg.sim.fps),
        });
        let r = Renderer::new(&cfg);
        assert_eq!((r.stage(0), r.stage(11)), (0, 1));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        // Shaded pixels per scene: the box may hide a pose's shadow, but not all of them.
        let mut shaded = [0usize; 2];
        for k in 0..12 {
            let learned: Vec<f64> = (0..3).map(|_| rng.random_range(-60.0..60.0)).collect();
            let q = cfg.arm.full_joints(&learned);
            let caps = forward(&cfg.arm, &q).capsules(&cfg.arm.radii_m);
            for c in 0..2 {
                let view = &r.views[c];
                let scene = &view.stages[r.stage(k)].scene;
                let gain = r.gain(c, k);
                let mut culled = Scratch::default();
                r.prepare_view(c, k, &mut culled);
                let mut all = culled.clone();
                r.cast_shadows(view, &caps, gain, &mut culled);
                let occluders = occluders(view, &caps);
                for i in 0..view.rays.len() {
                    if !casts_onto(scene, i) {
                        continue;
                    }
                    let p = surface_point(&view.rays, scene, i);
                    let occ = occluders
                        .iter()
                        .map(|oc| oc.occlusion(p, view.light))
                        .fold(0.0f32, f32::max);
                    if occ > 0.0 {
                        shaded[r.stage(k)] += 1;
                        shade(scene, i, occ, gain, &all.noise, 3, &mut all.plate);
                    }
                }
                assert!(culled.plate == all.plate, "pose {k} camera {c}");
            }
        }
        assert!(
            shaded.iter().all(|&n| n > 0),
            "shadows in each scene: {shaded:?}"
        );
    }

    fn lab() -> Config {
        let mut cfg = Config::embedded().unwrap();
        cfg.sim.scene = ScenePreset::Lab;
        cfg
    }

    #[test]
    fn the_lab_arm_casts_a_shadow_that_is_not_in_the_mask() {
        let cfg = lab();
        let r = Renderer::new(&cfg);
        let q = cfg.arm.full_joints(&[0.0, 0.0, 0.0]);
        let pair = r.render(&q, 3);
        for c in 0..2 {
            let plate = r.background(c, 3);
            let (frame, mask) = (&pair.frames[c], &pair.masks[c]);
            // Pixels outside the mask that the arm darkens: its shadow.
            let darker = (0..mask.pixels().len())
                .filter(|&i| mask.pixels()[i] == 0)
                .filter(|&i| {
                    let s = |img: &RgbImage| {
                        img.pixels()[3 * i..3 * i + 3]
                            .iter()
                            .map(|&v| v as u32)
                            .sum::<u32>()
                    };
                    s(frame) * 10 < s(&plate) * 8
                })
                .count();
            let arm = mask.pixels().iter().filter(|&&m| m != 0).count();
            assert!(
                darker > arm / 10,
                "camera {c}: {darker} shadow pixels for {arm} arm pixels"
            );
        }
    }

    #[test]
    fn lab_edges_are_anti_aliased_and_noise_is_per_channel() {
        let cfg = lab();
        let r = Renderer::new(&cfg);
        let q = cfg.arm.full_joints(&[20.0, 10.0, -20.0]);
        let pair = r.render(&q, 0);
        let (frame, mask) = (&pair.frames[0], &pair.masks[0]);
        let w = 640;
        // Pixels just outside the silhouette, next to it, that mix arm and
        // background: neither the plate's value nor the arm's.
        let plate = r.background(0, 0);
        let mixed = (w + 1..mask.pixels().len() - w - 1)
            .filter(|&i| mask.pixels()[i] == 0 && mask.pixels()[i + 1] == 255)
            .filter(|&i| frame.pixels()[3 * i] != plate.pixels()[3 * i])
            .count();
        assert!(mixed > 20, "{mixed} blended edge pixels");
        // The channels of a neutral arm pixel differ by noise.
        let arm: Vec<usize> = (0..mask.pixels().len())
            .filter(|&i| mask.pixels()[i] != 0)
            .collect();
        let unequal = arm.iter().filter(|&&i| {
            let p = &frame.pixels()[3 * i..3 * i + 3];
            p[0] != p[1] || p[1] != p[2]
        });
        assert!(unequal.count() > arm.len() / 2);
    }
}
