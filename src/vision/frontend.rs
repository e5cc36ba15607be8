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

/// Wall time of each stage in the last call, both cameras together.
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
}

pub struct Frontend {
    cfg: Config,
    width: u32,
    height: u32,
    /// Built from the background frames, or from the first pair seen.
    subtractors: Option<[Box<dyn Subtractor>; 2]>,
    post: PostFilter,
    masks: [GrayImage; 2],
    downscaler: Downscaler,
    downscaled: [Vec<f32>; 2],
    stage1: [SparseProjection; 2],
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
        let subtractors = match backgrounds {
            Some(bg) => {
                for (c, img) in bg.iter().enumerate() {
                    check_size(
                        &format!("background frame of camera {c}"),
                        img,
                        width,
                        height,
                    )?;
                }
                Some([0, 1].map(|c| subtractor::build(cfg, c, bg[c])))
            }
            None => None,
        };
        let downscaler = Downscaler::new((width, height), (v.downscale[0], v.downscale[1]));
        let d1 = downscaler.len();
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
        let stage2 =
            SparseProjection::generate(2 * k1, k2, v.density(2 * k1), layout2, &mut next_stream());
        Ok(Self {
            cfg: cfg.clone(),
            width,
            height,
            subtractors,
            post: PostFilter::new(&v.post_filter),
            masks: [GrayImage::new(width, height), GrayImage::new(width, height)],
            downscaled: [vec![0.0; d1], vec![0.0; d1]],
            downscaler,
            stage1,
            stage2,
            concat: vec![0.0; 2 * k1],
            times: StageTimes::default(),
        })
    }

    /// One synchronized pair in video order → y (len = dim(), default 7175).
    pub fn features(&mut self, pair: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(pair, "frame")?;
        let t0 = Instant::now();
        let cfg = &self.cfg;
        let subtractors = self
            .subtractors
            .get_or_insert_with(|| [0, 1].map(|c| subtractor::build(cfg, c, pair[c])));
        for c in 0..2 {
            subtractors[c].apply(pair[c], &mut self.masks[c])?;
        }
        let t1 = Instant::now();
        for mask in &mut self.masks {
            self.post.apply(mask);
        }
        self.times.subtraction = t1 - t0;
        self.times.post_filter = t1.elapsed();
        self.project_masks()
    }

    /// The same pipeline from given silhouettes (0/255 masks), skipping
    /// subtraction (`train --masks`). Any non-zero pixel counts as set;
    /// the post-filter does not run on given masks.
    pub fn features_from_masks(&mut self, masks: [&GrayImage; 2]) -> Result<Vec<f32>, VisionError> {
        self.check_pair(masks, "mask")?;
        for (own, given) in self.masks.iter_mut().zip(masks) {
            own.pixels_mut().copy_from_slice(given.pixels());
        }
        self.times.subtraction = Duration::ZERO;
        self.times.post_filter = Duration::ZERO;
        self.project_masks()
    }

    /// The last computed full-size silhouettes (for `visroad silhouettes`,
    /// inspection, obstacle checks).
    pub fn last_masks(&self) -> [&GrayImage; 2] {
        [&self.masks[0], &self.masks[1]]
    }

    /// The last downscaled silhouettes (fill fraction per 220x165 cell, row-major).
    pub fn last_downscaled(&self) -> [&[f32]; 2] {
        [&self.downscaled[0], &self.downscaled[1]]
    }

    /// Length of y.
    pub fn dim(&self) -> usize {
        self.stage2.output_dim()
    }

    /// Per-stage wall time of the last `features` / `features_from_masks` call.
    pub fn last_times(&self) -> StageTimes {
        self.times
    }

    /// Downscale of both masks, then both projection stages.
    fn project_masks(&mut self) -> Result<Vec<f32>, VisionError> {
        let t0 = Instant::now();
        for c in 0..2 {
            self.downscaler
                .apply(&self.masks[c], &mut self.downscaled[c])?;
        }
        let t1 = Instant::now();
        let (a, b) = self.concat.split_at_mut(self.stage1[0].output_dim());
        self.stage1[0].project(&self.downscaled[0], a);
        self.stage1[1].project(&self.downscaled[1], b);
        let mut y = vec![0.0; self.dim()];
        self.stage2.project(&self.concat, &mut y);
        self.times.downscale = t1 - t0;
        self.times.projection = t1.elapsed();
        Ok(y)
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
