//! `[vision]`: the image front end, from frames to the feature vector `y`:
//! background subtraction, mask post-filter, area downscale, and the two
//! sparse random projections.

use serde::Deserialize;

use super::CameraConfig;
use super::validate::{Violation, fail, positive};

/// `[vision]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisionConfig {
    /// Which background subtractor cuts out the arm.
    pub subtractor: SubtractorKind,
    /// Clean-up steps applied to each mask, in order (empty: off).
    #[serde(default)]
    pub post_filter: Vec<PostFilterStep>,
    /// Size `[width, height]` the silhouettes are averaged down to.
    pub downscale: [u32; 2],
    /// Output dimensions of projection stage 1 (per camera) and stage 2.
    pub projection_dims: [usize; 2],
    /// Share of non-zero projection entries; absent: 1/sqrt(input dimension)
    /// per stage (Li, Hastie and Church's "very sparse" choice).
    #[serde(default)]
    pub projection_density: Option<f64>,
    pub vibe: VibeConfig,
    pub gaussian: GaussianConfig,
}

/// Background subtractors behind the `Subtractor` trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SubtractorKind {
    /// ViBe (Barnich & Van Droogenbroeck 2011); patented, see the README.
    Vibe,
    /// Per-pixel running Gaussian with selective update (unencumbered).
    Gaussian,
}

/// One step of the mask post-filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PostFilterStep {
    /// 3x3 median (majority of the 9 pixels).
    Median3,
    /// 3x3 erosion then dilation: removes specks.
    Open3,
    /// 3x3 dilation then erosion: bridges one-pixel gaps.
    Close3,
    /// Background regions that do not reach the image border become foreground.
    FillHoles,
}

/// `[vision.vibe]`: the paper's parameters.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VibeConfig {
    /// Samples per pixel (N).
    pub samples: u32,
    /// Matching radius in grey levels (R): a sample matches when |x - s| < R.
    pub radius: u32,
    /// Matches needed to call a pixel background (#min).
    pub min_matches: u32,
    /// Time subsampling factor (φ): a background pixel updates its own model
    /// and, independently, a neighbour's with probability 1/φ each.
    pub subsampling: u32,
}

/// `[vision.gaussian]`: running Gaussian per pixel.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianConfig {
    /// Weight of the new frame in the running mean and variance (background pixels only).
    pub learning_rate: f64,
    /// A pixel is foreground when |x - mean| exceeds this many standard deviations.
    pub threshold_sigma: f64,
    /// Floor of the standard deviation, in grey levels.
    pub min_sigma: f64,
    /// Standard deviation every pixel starts with, in grey levels.
    pub init_sigma: f64,
}

impl VisionConfig {
    /// Density of a stage whose input has `input_dim` entries.
    pub fn density(&self, input_dim: usize) -> f64 {
        self.projection_density
            .unwrap_or_else(|| 1.0 / (input_dim as f64).sqrt())
    }

    pub(super) fn validate(&self, camera: &CameraConfig) -> Result<(), Violation> {
        let [dw, dh] = self.downscale;
        if dw == 0 || dh == 0 || dw > camera.width || dh > camera.height {
            return fail(
                "vision.downscale",
                format!(
                    "{dw}x{dh} must be at least 1x1 and at most the capture size {}x{}",
                    camera.width, camera.height
                ),
            );
        }
        for d in self.projection_dims {
            if d == 0 || d > 1 << 16 {
                return fail(
                    "vision.projection_dims",
                    format!("each dimension must be within 1..=65536, got {d}"),
                );
            }
        }
        if let Some(p) = self.projection_density
            && !(p > 0.0 && p <= 1.0)
        {
            return fail(
                "vision.projection_density",
                format!("must be within (0, 1], got {p}"),
            );
        }
        let v = &self.vibe;
        if !(1..=255).contains(&v.samples) {
            return fail(
                "vision.vibe.samples",
                format!("must be within 1..=255, got {}", v.samples),
            );
        }
        if !(1..=256).contains(&v.radius) {
            return fail(
                "vision.vibe.radius",
                format!("must be within 1..=256 grey levels, got {}", v.radius),
            );
        }
        if v.min_matches == 0 || v.min_matches > v.samples {
            return fail(
                "vision.vibe.min_matches",
                format!(
                    "must be within 1..={} (vision.vibe.samples), got {}",
                    v.samples, v.min_matches
                ),
            );
        }
        if !(1..=4096).contains(&v.subsampling) {
            return fail(
                "vision.vibe.subsampling",
                format!("must be within 1..=4096, got {}", v.subsampling),
            );
        }
        let g = &self.gaussian;
        if !(g.learning_rate > 0.0 && g.learning_rate <= 1.0) {
            return fail(
                "vision.gaussian.learning_rate",
                format!("must be within (0, 1], got {}", g.learning_rate),
            );
        }
        positive("vision.gaussian.threshold_sigma", g.threshold_sigma)?;
        positive("vision.gaussian.min_sigma", g.min_sigma)?;
        positive("vision.gaussian.init_sigma", g.init_sigma)
    }
}
