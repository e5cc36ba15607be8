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
    /// Run the two cameras' halves of the front end on two threads.
    #[serde(default = "parallel_by_default")]
    pub parallel_cameras: bool,
    /// The colour space frames are subtracted in.
    #[serde(default)]
    pub color: ColorSpace,
    pub vibe: VibeConfig,
    pub gaussian: GaussianConfig,
    #[serde(default)]
    pub shadow: ShadowConfig,
    #[serde(default)]
    pub gain: GainConfig,
    #[serde(default)]
    pub health: HealthConfig,
}

/// Which channels the subtractors compare.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorSpace {
    /// R, G and B: frames must be colour (RGB, YUYV, MJPEG, colour PNG).
    #[default]
    Rgb,
    /// BT.601 luma only: any frame is converted to gray.
    Gray,
}

impl ColorSpace {
    /// Channels per pixel of the working image.
    pub fn channels(self) -> usize {
        match self {
            Self::Rgb => 3,
            Self::Gray => 1,
        }
    }
}

/// `[vision.shadow]`: a pixel darker than its background by a ratio in
/// `[min_ratio, max_ratio]` whose colour keeps its direction (chromaticity
/// distortion at most `max_chroma` of its brightness) is a shadow, hence
/// background (Horprasert et al. 1999; Cucchiara et al. 2003).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowConfig {
    pub enabled: bool,
    /// Darkest shadow, as a share of the background's brightness.
    pub min_ratio: f64,
    /// Faintest shadow: darker than this share of the background to count.
    pub max_ratio: f64,
    /// Largest colour change, |x - αb|₁ / |x|₁ after scaling b to x's brightness.
    pub max_chroma: f64,
}

impl Default for ShadowConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            min_ratio: 0.4,
            max_ratio: 0.95,
            max_chroma: 0.05,
        }
    }
}

/// `[vision.gain]`: per-camera global gain compensation. Each frame's gain
/// is the median ratio of its brightness to the background model's over
/// the pixels that were background in the previous frame; the frame is
/// divided by it before subtraction, so a global light change does not
/// flood the mask.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainConfig {
    pub enabled: bool,
    /// Gains within this distance of 1 are left alone (the models follow
    /// slow drift by themselves).
    pub deadband: f64,
}

impl Default for GainConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            deadband: 0.02,
        }
    }
}

/// `[vision.health]`: when a camera's view counts as disturbed (moved,
/// covered, blinded).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthConfig {
    /// Foreground share of the frame above which the view is disturbed at once.
    pub max_foreground: f64,
    /// Foreground share no arm silhouette reaches: above it for longer than
    /// `hold_s`, the view is disturbed.
    pub max_silhouette: f64,
    /// Seconds a implausible silhouette may last (and a sane one must last
    /// again before the view counts as healthy).
    pub hold_s: f64,
}

impl Default for HealthConfig {
    fn default() -> Self {
        Self {
            max_foreground: 0.6,
            max_silhouette: 0.1,
            hold_s: 0.5,
        }
    }
}

fn parallel_by_default() -> bool {
    true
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
    /// 7x7 dilation then erosion: bridges gaps up to three pixels wide
    /// (camouflaged stripes across the arm).
    Close7,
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
    /// Whether background pixels also update a random 8-neighbour's model
    /// (the paper's spatial propagation; off: only their own model).
    pub propagation: bool,
    /// In colour, a sample matches when the L1 distance over the three
    /// channels is below this many times R (the noise of a sum of three
    /// channels grows by less than 3, a hue change spreads over all three).
    #[serde(default = "color_radius_scale")]
    pub color_radius_scale: f64,
    /// Pixels within this many pixels of the raw foreground (or of a
    /// shadow) update no model, their own or a neighbour's (ViBe+).
    #[serde(default)]
    pub update_margin: u32,
    /// Where the first samples come from (the background frame, or the
    /// first frame without one).
    #[serde(default)]
    pub init: VibeInit,
    /// Each first sample's channels get uniform noise in
    /// `[-init_noise, init_noise]` grey levels (0: none), so that the
    /// sensor noise of the frames that follow lies within the model's
    /// spread instead of outside a copy of one noisy frame.
    #[serde(default)]
    pub init_noise: u32,
}

/// How ViBe fills its model from one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VibeInit {
    /// Every sample is a random 8-neighbour's value (the paper).
    Neighbours,
    /// Every sample is the pixel's own value (the authors' reference code,
    /// with `init_noise = 10` there): a textured background keeps its
    /// detail, and the model starts as tight as the frame allows.
    #[default]
    Pixel,
}

fn color_radius_scale() -> f64 {
    3.0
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
        positive("vision.gaussian.init_sigma", g.init_sigma)?;
        if v.update_margin > 16 {
            return fail(
                "vision.vibe.update_margin",
                format!("must be within 0..=16 pixels, got {}", v.update_margin),
            );
        }
        if v.init_noise > 64 {
            return fail(
                "vision.vibe.init_noise",
                format!("must be within 0..=64 grey levels, got {}", v.init_noise),
            );
        }
        let scaled = v.radius as f64 * v.color_radius_scale;
        if !(v.color_radius_scale >= 1.0 && scaled <= 765.0) {
            return fail(
                "vision.vibe.color_radius_scale",
                format!(
                    "must be at least 1 and keep radius x scale within 765, got {}",
                    v.color_radius_scale
                ),
            );
        }
        let s = &self.shadow;
        if !(0.0 < s.min_ratio && s.min_ratio < s.max_ratio && s.max_ratio < 1.0) {
            return fail(
                "vision.shadow",
                format!(
                    "need 0 < min_ratio < max_ratio < 1, got {} and {}",
                    s.min_ratio, s.max_ratio
                ),
            );
        }
        if !(s.max_chroma > 0.0 && s.max_chroma < 1.0) {
            return fail(
                "vision.shadow.max_chroma",
                format!("must be within (0, 1), got {}", s.max_chroma),
            );
        }
        if !(0.0..0.5).contains(&self.gain.deadband) {
            return fail(
                "vision.gain.deadband",
                format!("must be within [0, 0.5), got {}", self.gain.deadband),
            );
        }
        let h = &self.health;
        if !(0.0 < h.max_silhouette
            && h.max_silhouette <= h.max_foreground
            && h.max_foreground <= 1.0)
        {
            return fail(
                "vision.health",
                format!(
                    "need 0 < max_silhouette <= max_foreground <= 1, got {} and {}",
                    h.max_silhouette, h.max_foreground
                ),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, ConfigSource, DEFAULT_TOML};

    fn with(replace: &str, by: &str) -> String {
        assert!(
            DEFAULT_TOML.contains(replace),
            "{replace:?} not in the default"
        );
        let text = DEFAULT_TOML.replacen(replace, by, 1);
        match Config::from_toml(&text, ConfigSource::File("v.toml".into())) {
            Ok(_) => panic!("{by:?} was accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn defaults_are_the_papers() {
        let v = Config::embedded().unwrap().vision;
        let p = v.vibe;
        assert_eq!(
            (
                p.samples,
                p.radius,
                p.min_matches,
                p.subsampling,
                p.propagation
            ),
            (20, 20, 2, 16, true)
        );
        assert_eq!((v.downscale, v.projection_dims), ([220, 165], [7175, 7175]));
        assert_eq!(v.density(36_300), 1.0 / 36_300f64.sqrt());
    }

    #[test]
    fn bad_values_name_their_key_and_line() {
        let msg = with("radius = 20 ", "radius = 0 ");
        assert!(
            msg.contains("vision.vibe.radius") && msg.contains("v.toml:"),
            "{msg}"
        );
        let msg = with("min_matches = 2 ", "min_matches = 21 ");
        assert!(msg.contains("vision.vibe.min_matches"), "{msg}");
        let msg = with("downscale = [220, 165]", "downscale = [700, 165]");
        assert!(
            msg.contains("vision.downscale") && msg.contains("640x480"),
            "{msg}"
        );
        let msg = with(
            "projection_dims = [7175, 7175]",
            "projection_dims = [70000, 7175]",
        );
        assert!(msg.contains("vision.projection_dims"), "{msg}");
        let msg = with("learning_rate = 0.02", "learning_rate = 0.0");
        assert!(msg.contains("vision.gaussian.learning_rate"), "{msg}");
        let msg = with("# projection_density = 0.005", "projection_density = 1.5");
        assert!(msg.contains("vision.projection_density"), "{msg}");
    }

    #[test]
    fn unknown_names_are_refused() {
        let msg = with("subtractor = \"vibe\"", "subtractor = \"mog2\"");
        assert!(msg.contains("mog2"), "{msg}");
        let msg = with(
            "post_filter = [\"open3\", \"close7\", \"fill_holes\"]",
            "post_filter = [\"blur\"]",
        );
        assert!(msg.contains("blur"), "{msg}");
    }
}
