//! The whole image half of the pipeline for one synchronized frame pair:
//! background subtraction per camera, the optional mask post-filter, area
//! downscale, stage-1 projection per camera, concatenation, stage-2
//! projection → y. Online estimation and offline training both use it.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::GrayImage;

use super::VisionError;
use super::downscale::Downscaler;
use super::postfilter::PostFilter;
use super::projection::{Layout, SparseProjection};
use super::subtractor::{self, Subtractor, check_size};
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

/// One camera's half: its subtractor, silhouette, downscale and stage-1
/// projection. The two halves share nothing, so they can run at once.
struct CameraPath {
    camera: usize,
    /// Built from the background frame, or from the first frame seen.
    subtractor: Option<Box<dyn Subtractor>>,
    post: PostFilter,
    mask: GrayImage,
    downscaler: Downscaler,
    downscaled: Vec<f32>,
    stage1: SparseProjection,
    times: StageTimes,
}

impl CameraPath {
    /// Subtraction and post-filter of `frame`, then [`project`](Self::project).
    fn features(
        &mut self,
        cfg: &Config,
        frame: &GrayImage,
        out: &mut [f32],
    ) -> Result<(), VisionError> {
        let t0 = Instant::now();
        let c = self.camera;
        self.subtractor
            .get_or_insert_with(|| subtractor::build(cfg, c, frame))
            .apply(frame, &mut self.mask)?;
        let t1 = Instant::now();
        self.post.apply(&mut self.mask);
        self.times.subtraction = t1 - t0;
        self.times.post_filter = t1.elapsed();
        self.project(out)
    }

    /// Downscale of the silhouette, then stage 1 into `out`.
    fn project(&mut self, out: &mut [f32]) -> Result<(), VisionError> {
        let t0 = Instant::now();
        self.downscaler.apply(&self.mask, &mut self.downscaled)?;
        let t1 = Instant::now();
        self.stage1.project(&self.downscaled, out);
        self.times.downscale = t1 - t0;
        self.times.projection = t1.elapsed();
        Ok(())
    }
}

/// The image half of the pipeline, reused across frame pairs (model state
/// and scratch buffers live here).
pub struct Frontend {
    cfg: Config,
    width: u32,
    height: u32,
    paths: [CameraPath; 2],
    stage2: SparseProjection,
    /// Both stage-1 outputs, camera 0 first: the input of stage 2.
    concat: Vec<f32>,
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
        let paths = [0, 1].map(|c| CameraPath {
            camera: c,
            subtractor: backgrounds.map(|bg| subtractor::build(cfg, c, bg[c])),
            post: PostFilter::new(&v.post_filter),
            mask: GrayImage::new(width, height),
            downscaler: downscaler(),
            downscaled: vec![0.0; d1],
            stage1: SparseProjection::generate(
                d1,
                k1,
                v.density(d1),
                Layout::ByInput,
                &mut next_stream(),
            ),
            times: StageTimes::default(),
        });
        let layout2 = if 2 * k1 <= 1 << 16 {
            Layout::ByOutput
        } else {
            Layout::ByInput
        };
        let stage2 =
            SparseProjection::generate(2 * k1, k2, v.density(2 * k1), layout2, &mut next_stream());
        Ok(Self {
            cfg: cfg.clone(),
            width,
            height,
            paths,
            stage2,
            concat: vec![0.0; 2 * k1],
            times: StageTimes::default(),
        })
    }

    /// One synchronized pair in video order → y (len = dim(), default 7175).
    /// With `vision.parallel_cameras` camera 1's half runs on a second
    /// thread while this one runs camera 0's: same result, about half the
    /// wall time on two free cores.
    pub fn features(&mut self, pair: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(pair, "frame")?;
        let cfg = &self.cfg;
        let (a, b) = self.concat.split_at_mut(self.paths[0].stage1.output_dim());
        let [p0, p1] = &mut self.paths;
        if cfg.vision.parallel_cameras {
            std::thread::scope(|s| {
                let second = s.spawn(|| p1.features(cfg, pair[1], b));
                let first = p0.features(cfg, pair[0], a);
                let second = second
                    .join()
                    .unwrap_or_else(|e| std::panic::resume_unwind(e));
                first.and(second)
            })?;
        } else {
            p0.features(cfg, pair[0], a)?;
            p1.features(cfg, pair[1], b)?;
        }
        Ok(self.stage2_features())
    }

    /// The same pipeline from given silhouettes (0/255 masks), skipping
    /// subtraction (`train --masks`). Any non-zero pixel counts as set;
    /// the post-filter does not run on given masks.
    pub fn features_from_masks(&mut self, masks: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(masks, "mask")?;
        let (a, b) = self.concat.split_at_mut(self.paths[0].stage1.output_dim());
        for ((path, given), out) in self.paths.iter_mut().zip(masks).zip([a, b]) {
            path.mask.pixels_mut().copy_from_slice(given.pixels());
            path.times.subtraction = Duration::ZERO;
            path.times.post_filter = Duration::ZERO;
            path.project(out)?;
        }
        Ok(self.stage2_features())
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
        self.stage2.output_dim()
    }

    /// Per-stage time of the last `features` / `features_from_masks` call.
    pub fn last_times(&self) -> StageTimes {
        self.times
    }

    /// Stage 2 over both stage-1 outputs; collects the stage times.
    fn stage2_features(&mut self) -> Vec<f32> {
        let t0 = Instant::now();
        let mut y = vec![0.0; self.dim()];
        self.stage2.project(&self.concat, &mut y);
        let mut times = StageTimes::default();
        for p in &self.paths {
            times.add(&p.times);
        }
        times.projection += t0.elapsed();
        self.times = times;
        y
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
