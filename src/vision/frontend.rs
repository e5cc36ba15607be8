//! The whole image half of the pipeline for one synchronized frame pair:
//! background subtraction per camera, the optional mask post-filter, area
//! downscale, stage-1 projection per camera, concatenation, stage-2
//! projection → y. Online estimation and offline training both use it.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::{Frame, GrayImage};

use super::VisionError;
use super::convert::to_gray_into;
use super::downscale::Downscaler;
use super::postfilter::PostFilter;
use super::projection::{Layout, SparseProjection};
use super::subtractor::{self, Subtractor, check_size};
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

/// One camera's half: its subtractor, silhouette, downscale, stage-1
/// projection, and its columns of stage 2 (stage 2 is linear, so y is the
/// sum of the two halves' parts). The halves share nothing, so they can
/// run at once.
struct CameraPath {
    camera: usize,
    /// Built from the background frame, or from the first frame seen.
    subtractor: Option<Box<dyn Subtractor>>,
    post: PostFilter,
    mask: GrayImage,
    downscaler: Downscaler,
    downscaled: Vec<f32>,
    stage1: SparseProjection,
    stage1_out: Vec<f32>,
    stage2: SparseProjection,
    /// This camera's part of y.
    part: Vec<f32>,
    /// The last frame and its raw classification (kept in place: fresh
    /// frame-sized buffers would cost page faults every frame), and whether
    /// the subtractor has yet to learn from them.
    last: (GrayImage, GrayImage),
    unlearnt: bool,
    times: StageTimes,
}

impl CameraPath {
    /// Subtraction (the model learns from the previous frame first if
    /// [`learn`](Self::learn) has not run) and post-filter of `frame`, then
    /// [`project`](Self::project).
    fn features(&mut self, cfg: &Config, frame: &GrayImage) -> Result<(), VisionError> {
        let t0 = Instant::now();
        self.learn()?;
        self.last.0.pixels_mut().copy_from_slice(frame.pixels());
        self.classify_last(cfg, t0)
    }

    /// [`features`](Self::features) of a camera's frame, converted to gray
    /// straight into the buffer the subtractor learns from.
    fn features_of_frame(&mut self, cfg: &Config, frame: &Frame) -> Result<(), VisionError> {
        let t0 = Instant::now();
        self.learn()?;
        to_gray_into(frame, &mut self.last.0)?;
        self.classify_last(cfg, t0)
    }

    /// Classifies the frame in `last.0` (its raw mask kept in `last.1` for
    /// learning), post-filters it, projects it; stage times from `t0`.
    fn classify_last(&mut self, cfg: &Config, t0: Instant) -> Result<(), VisionError> {
        let c = self.camera;
        let frame = &self.last.0;
        self.subtractor
            .get_or_insert_with(|| subtractor::build(cfg, c, frame))
            .classify(frame, &mut self.mask)?;
        self.last.1.pixels_mut().copy_from_slice(self.mask.pixels());
        self.unlearnt = true;
        let t1 = Instant::now();
        self.post.apply(&mut self.mask);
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
    pub fn new(cfg: &Config, backgrounds: Option<[&GrayImage; 2]>) -> Result<Self, VisionError> {
        let (width, height) = (cfg.cameras[0].width, cfg.cameras[0].height);
        let v = &cfg.vision;
        if let Some(bg) = backgrounds {
            for (c, img) in bg.iter().enumerate() {
                check_size(
                    &format!("background frame of camera {c}"),
                    img,
                    width,
                    height,
                )?;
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
                subtractor: backgrounds.map(|bg| subtractor::build(cfg, c, bg[c])),
                post: PostFilter::new(&v.post_filter),
                mask: GrayImage::new(width, height),
                downscaler: downscaler(),
                downscaled: vec![0.0; d1],
                stage1,
                stage1_out: vec![0.0; k1],
                stage2,
                part: vec![0.0; k2],
                last: (GrayImage::new(width, height), GrayImage::new(width, height)),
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

    /// One synchronized pair in video order → y (len = dim(), default 7175).
    /// With `vision.parallel_cameras` camera 1's half runs on the front
    /// end's second thread while this one runs camera 0's: same result,
    /// about half the wall time on two free cores.
    pub fn features(&mut self, pair: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(pair, "frame")?;
        let cfg = &self.cfg;
        on_both(&mut self.paths, self.helper.as_ref(), |p| {
            p.features(cfg, pair[p.camera])
        })?;
        Ok(self.collect())
    }

    /// [`features`](Self::features) of a pair as the cameras deliver it
    /// (any [`PixelFormat`](visroad_camera::PixelFormat)): each camera's
    /// frame is converted on the thread that runs its half.
    pub fn features_of_frames(&mut self, pair: [&Frame; 2]) -> Result<Vec<f32>, VisionError> {
        for (c, f) in pair.iter().enumerate() {
            if (f.width, f.height) != (self.width, self.height) {
                return Err(VisionError::size(
                    format!("camera {c} frame"),
                    (self.width, self.height),
                    (f.width, f.height),
                ));
            }
        }
        let cfg = &self.cfg;
        on_both(&mut self.paths, self.helper.as_ref(), |p| {
            p.features_of_frame(cfg, pair[p.camera])
        })?;
        Ok(self.collect())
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
        self.check_pair(masks, "mask")?;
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
    fn check_pair(&self, pair: [&GrayImage; 2], what: &str) -> Result<(), VisionError> {
        let [a, b] = pair;
        if (a.width(), a.height()) != (b.width(), b.height()) {
            return Err(VisionError::PairMismatch {
                w0: a.width(),
                h0: a.height(),
                w1: b.width(),
                h1: b.height(),
            });
        }
        for (c, img) in pair.iter().enumerate() {
            check_size(&format!("camera {c} {what}"), img, self.width, self.height)?;
        }
        Ok(())
    }
}
