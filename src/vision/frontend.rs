//! The whole image half of the pipeline for one synchronized frame pair:
//! conversion to the configured colour space, gain compensation and
//! background subtraction per camera (shadows left out), the optional mask
//! post-filter, the view's health verdict, area
//! downscale, stage-1 projection per camera, concatenation, stage-2
//! projection → y. Online estimation and offline training both use it.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::{Frame, GrayImage};

use super::VisionError;
use super::convert::{FrameInput, load_checked};
use super::downscale::Downscaler;
use super::gain::GainCompensator;
use super::health::{EdgeProbe, HealthMonitor, ViewHealth};
use super::planes::Planes;
use super::postfilter::PostFilter;
use super::projection::{Layout, SparseProjection};
use super::subtractor::{self, FOREGROUND, Subtractor};
use super::worker::Worker;
use crate::config::Config;

/// Time of each stage in the last call, both cameras added together (so with
/// the cameras in parallel the wall time is less than the total).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    pub subtraction: Duration,
    pub post_filter: Duration,
    pub downscale: Duration,
    /// Both stages of projection.
    pub projection: Duration,
}

impl StageTimes {
    pub fn total(&self) -> Duration {
        self.subtraction + self.post_filter + self.downscale + self.projection
    }

    fn add(&mut self, other: &StageTimes) {
        self.subtraction += other.subtraction;
        self.post_filter += other.post_filter;
        self.downscale += other.downscale;
        self.projection += other.projection;
    }
}

/// One camera's half: its subtractor, gain compensation, view health,
/// silhouette, downscale, stage-1 projection, and its columns of stage 2
/// (stage 2 is linear, so y is the sum of the two halves' parts). The
/// halves share nothing, so they can run at once.
struct CameraPath {
    camera: usize,
    /// Built from the background frame, or from the first frame seen.
    subtractor: Option<Box<dyn Subtractor>>,
    gain: GainCompensator,
    health: HealthMonitor,
    /// The background's textured pixels, from the frame the model started from.
    probe: EdgeProbe,
    /// Frames classified so far (the clock of inputs without timestamps).
    frames_seen: u64,
    /// The last silhouette's share of the frame and of its textured pixels.
    shares: (f64, f64),
    post: PostFilter,
    mask: GrayImage,
    downscaler: Downscaler,
    downscaled: Vec<f32>,
    stage1: SparseProjection,
    stage1_out: Vec<f32>,
    stage2: SparseProjection,
    /// This camera's part of y.
    part: Vec<f32>,
    /// The last frame in the working colour space (gain-compensated) and
    /// its raw classification (kept in place: fresh frame-sized buffers
    /// would cost page faults every frame), whether the mask holds one yet,
    /// and whether the subtractor has yet to learn from them.
    last: (Planes, GrayImage),
    classified: bool,
    unlearnt: bool,
    times: StageTimes,
}

impl CameraPath {
    /// Subtraction (the model learns from the previous frame first if
    /// [`learn`](Self::learn) has not run) and post-filter of `input`,
    /// converted straight into the buffer the subtractor learns from, then
    /// [`project`](Self::project).
    fn features<I: FrameInput + ?Sized>(
        &mut self,
        cfg: &Config,
        input: &I,
        what: &str,
    ) -> Result<(), VisionError> {
        let t0 = Instant::now();
        self.learn()?;
        load_checked(input, cfg.vision.color, &mut self.last.0, what)?;
        // Inputs without a capture time are taken to come at the sim's rate.
        let t_ns = input
            .t_ns()
            .unwrap_or_else(|| (self.frames_seen as f64 * 1e9 / cfg.sim.fps) as u64);
        self.classify_last(cfg, t0, t_ns)
    }

    /// Compensates and classifies the frame in `last.0` (its raw mask kept
    /// in `last.1` for learning), takes the shadows out, post-filters,
    /// judges the view, projects; stage times from `t0`.
    fn classify_last(&mut self, cfg: &Config, t0: Instant, t_ns: u64) -> Result<(), VisionError> {
        let c = self.camera;
        if self.subtractor.is_none() {
            self.subtractor = Some(subtractor::build(cfg, c, &self.last.0));
            self.probe = EdgeProbe::new(&self.last.0);
        }
        let sub = self.subtractor.as_mut().expect("built above");
        let previous = self.classified.then_some(&self.last.1);
        self.gain
            .compensate(&mut self.last.0, previous, sub.as_ref());
        sub.classify(&self.last.0, &mut self.mask)?;
        self.last.1.pixels_mut().copy_from_slice(self.mask.pixels());
        (self.classified, self.unlearnt) = (true, true);
        self.frames_seen += 1;
        for m in self.mask.pixels_mut() {
            // Shadow is background in the silhouette (kept apart only for
            // the model's update).
            *m = if *m == FOREGROUND { FOREGROUND } else { 0 };
        }
        let textured = self.probe.share(self.mask.pixels());
        let t1 = Instant::now();
        self.post.apply(&mut self.mask);
        self.shares = (self.mask.nonzero_fraction(), textured);
        self.health.observe_frame(self.shares.0, textured, t_ns);
        self.times.subtraction = t1 - t0;
        self.times.post_filter = t1.elapsed();
        self.project()
    }

    /// The subtractor's update from the last classified frame, if pending.
    fn learn(&mut self) -> Result<(), VisionError> {
        if let (true, Some(sub)) = (self.unlearnt, self.subtractor.as_mut()) {
            self.unlearnt = false;
            sub.learn(&self.last.0, &self.last.1)?;
        }
        Ok(())
    }

    /// Downscale of the silhouette, then stage 1 and this camera's part of stage 2.
    fn project(&mut self) -> Result<(), VisionError> {
        let t0 = Instant::now();
        self.downscaler.apply(&self.mask, &mut self.downscaled)?;
        let t1 = Instant::now();
        self.stage1.project(&self.downscaled, &mut self.stage1_out);
        self.stage2.project(&self.stage1_out, &mut self.part);
        self.times.downscale = t1 - t0;
        self.times.projection = t1.elapsed();
        Ok(())
    }
}

/// `f` on both paths: camera 1's on `helper`'s thread while this one runs
/// camera 0's, else one after the other.
fn on_both(
    paths: &mut [CameraPath; 2],
    helper: Option<&Worker>,
    f: impl Fn(&mut CameraPath) -> Result<(), VisionError> + Sync,
) -> Result<(), VisionError> {
    let [p0, p1] = paths;
    match helper {
        Some(w) => {
            let (first, second) = w.join(|| f(p0), || f(p1));
            first.and(second)
        }
        None => {
            f(p0)?;
            f(p1)
        }
    }
}

/// The thread camera 1's half runs on with `vision.parallel_cameras`, or
/// `None`, with a warning, if the system refuses a thread: the halves then
/// run one after the other.
fn helper_thread() -> Option<Worker> {
    Worker::new("front end cam1")
        .map_err(|e| tracing::warn!(error = %e, "no thread for camera 1's front end; running both halves on one"))
        .ok()
}

/// The image half of the pipeline, reused across frame pairs (model state
/// and scratch buffers live here).
pub struct Frontend {
    cfg: Config,
    width: u32,
    height: u32,
    paths: [CameraPath; 2],
    /// Runs camera 1's half (see [`helper_thread`]).
    helper: Option<Worker>,
    times: StageTimes,
}

impl Frontend {
    /// Both subtractor models (per config; initialised from the background
    /// frames when given, else from the first frame pair) and both
    /// projection stages (regenerated from config seeds). `cfg` is a
    /// validated configuration, as `Config::load` and `Config::from_toml`
    /// return it.
    pub fn new<B: FrameInput + ?Sized>(
        cfg: &Config,
        backgrounds: Option<[&B; 2]>,
    ) -> Result<Self, VisionError> {
        let (width, height) = (cfg.cameras[0].width, cfg.cameras[0].height);
        let v = &cfg.vision;
        let channels = v.color.channels();
        let mut plates = [0, 1].map(|_| Planes::new(width, height, channels));
        if let Some(bg) = backgrounds {
            for (c, (img, plate)) in bg.iter().zip(&mut plates).enumerate() {
                let what = format!("background frame of camera {c}");
                load_checked(*img, v.color, plate, &what)?;
            }
        }
        let downscaler = || Downscaler::new((width, height), (v.downscale[0], v.downscale[1]));
        let d1 = downscaler().len();
        let [k1, k2] = v.projection_dims;
        let mut streams = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.projection);
        // One independent stream (2^128 draws apart) per camera and stage, so
        // changing one stage's size leaves the other matrices as they were.
        let mut next_stream = || {
            let s = streams.clone();
            streams.jump();
            s
        };
        // Silhouettes are mostly zero: stage 1 walks the non-zero inputs.
        // Stage 2's input is dense: it gathers per output where indices fit.
        let stage1 = [0, 1].map(|_| {
            SparseProjection::generate(d1, k1, v.density(d1), Layout::ByInput, &mut next_stream())
        });
        let layout2 = if 2 * k1 <= 1 << 16 {
            Layout::ByOutput
        } else {
            Layout::ByInput
        };
        // Its input is camera 0's stage-1 output, then camera 1's.
        let stage2 =
            SparseProjection::generate(2 * k1, k2, v.density(2 * k1), layout2, &mut next_stream())
                .split_inputs(k1);
        let mut halves = stage1.into_iter().zip(stage2);
        let paths = [0, 1].map(|c| {
            let (stage1, stage2) = halves.next().expect("one per camera");
            CameraPath {
                camera: c,
                subtractor: backgrounds.map(|_| subtractor::build(cfg, c, &plates[c])),
                gain: GainCompensator::new(&v.gain),
                health: HealthMonitor::new(&v.health),
                probe: backgrounds.map_or_else(EdgeProbe::default, |_| EdgeProbe::new(&plates[c])),
                frames_seen: 0,
                shares: (0.0, 0.0),
                post: PostFilter::new(&v.post_filter),
                mask: GrayImage::new(width, height),
                downscaler: downscaler(),
                downscaled: vec![0.0; d1],
                stage1,
                stage1_out: vec![0.0; k1],
                stage2,
                part: vec![0.0; k2],
                last: (
                    Planes::new(width, height, channels),
                    GrayImage::new(width, height),
                ),
                classified: false,
                unlearnt: false,
                times: StageTimes::default(),
            }
        });
        Ok(Self {
            cfg: cfg.clone(),
            width,
            height,
            paths,
            helper: v.parallel_cameras.then(helper_thread).flatten(),
            times: StageTimes::default(),
        })
    }

    /// One synchronized pair in video order → y (len = dim(), default
    /// 7175). The inputs may be gray or colour images or frames as cameras
    /// deliver them (any [`PixelFormat`](visroad_camera::PixelFormat)); each
    /// is converted to `vision.color` on the thread that runs its half.
    /// With `vision.parallel_cameras` camera 1's half runs on the front
    /// end's second thread while this one runs camera 0's: same result,
    /// about half the wall time on two free cores.
    pub fn features<I: FrameInput + ?Sized>(
        &mut self,
        pair: [&I; 2],
    ) -> Result<Vec<f32>, VisionError> {
        self.check_pair(pair.map(|p| p.size()), "frame")?;
        let cfg = &self.cfg;
        let what = [0, 1].map(|c| format!("camera {c} frame"));
        on_both(&mut self.paths, self.helper.as_ref(), |p| {
            p.features(cfg, pair[p.camera], &what[p.camera])
        })?;
        Ok(self.collect())
    }

    /// [`features`](Self::features) of a pair of captured frames.
    pub fn features_of_frames(&mut self, pair: [&Frame; 2]) -> Result<Vec<f32>, VisionError> {
        self.features(pair)
    }

    /// Each camera's view verdict after the last pair: whether its
    /// silhouette can be trusted (see [`ViewHealth`]).
    pub fn view_health(&self) -> [ViewHealth; 2] {
        [self.paths[0].health.state(), self.paths[1].health.state()]
    }

    /// Each camera's last silhouette as shares of its frame and of the
    /// background's textured pixels: what [`view_health`](Self::view_health)
    /// judges.
    pub fn last_foreground(&self) -> [(f64, f64); 2] {
        [self.paths[0].shares, self.paths[1].shares]
    }

    /// The gain each camera's last frame was divided by (1: none).
    pub fn last_gains(&self) -> [f32; 2] {
        [self.paths[0].gain.last(), self.paths[1].gain.last()]
    }

    /// The background models' update from the last pair, which `features`
    /// otherwise does first thing for the next pair: the daemon calls it
    /// once the pair's estimate is out, so the update is not in the
    /// estimate's latency. Same results either way.
    pub fn learn(&mut self) -> Result<(), VisionError> {
        if !self.paths.iter().any(|p| p.unlearnt) {
            return Ok(());
        }
        on_both(&mut self.paths, self.helper.as_ref(), CameraPath::learn)
    }

    /// The same pipeline from given silhouettes (0/255 masks), skipping
    /// subtraction (`train --masks`). Any non-zero pixel counts as set;
    /// the post-filter does not run on given masks.
    pub fn features_from_masks(&mut self, masks: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(masks.map(|m| (m.width(), m.height())), "mask")?;
        for (path, given) in self.paths.iter_mut().zip(masks) {
            path.mask.pixels_mut().copy_from_slice(given.pixels());
            path.times.subtraction = Duration::ZERO;
            path.times.post_filter = Duration::ZERO;
            path.project()?;
        }
        Ok(self.collect())
    }

    /// The last computed full-size silhouettes (for `visroad silhouettes`,
    /// inspection, obstacle checks).
    pub fn last_masks(&self) -> [&GrayImage; 2] {
        [&self.paths[0].mask, &self.paths[1].mask]
    }

    /// The last downscaled silhouettes (fill fraction per 220x165 cell, row-major).
    pub fn last_downscaled(&self) -> [&[f32]; 2] {
        [&self.paths[0].downscaled, &self.paths[1].downscaled]
    }

    /// Length of y.
    pub fn dim(&self) -> usize {
        self.paths[0].part.len()
    }

    /// Per-stage time of the last `features` / `features_from_masks` call.
    pub fn last_times(&self) -> StageTimes {
        self.times
    }

    /// y from the two cameras' parts; collects the stage times.
    fn collect(&mut self) -> Vec<f32> {
        let [a, b] = &self.paths;
        let mut times = a.times;
        times.add(&b.times);
        self.times = times;
        a.part.iter().zip(&b.part).map(|(x, y)| x + y).collect()
    }

    /// Both images the same size, and that size the configured capture size.
    fn check_pair(&self, sizes: [(u32, u32); 2], what: &str) -> Result<(), VisionError> {
        let [(w0, h0), (w1, h1)] = sizes;
        if (w0, h0) != (w1, h1) {
            return Err(VisionError::PairMismatch { w0, h0, w1, h1 });
        }
        for (c, size) in sizes.into_iter().enumerate() {
            if size != (self.width, self.height) {
                return Err(VisionError::size(
                    format!("camera {c} {what}"),
                    (self.width, self.height),
                    size,
                ));
            }
        }
        Ok(())
    }
}
