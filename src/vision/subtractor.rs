//! The interface every background subtractor implements, and the choice
//! between them that `vision.subtractor` makes.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::GrayImage;

use super::VisionError;
use super::gaussian::RunningGaussian;
use super::planes::Planes;
use super::vibe::Vibe;
use crate::config::{Config, SubtractorKind};

/// Raw mask value of a pixel that is foreground.
pub const FOREGROUND: u8 = 255;
/// Raw mask value of a pixel explained as background in shadow: not in the
/// silhouette, and not learnt from either.
pub const SHADOW: u8 = 127;

/// A per-camera background model over frames in the configured colour space.
pub trait Subtractor: Send {
    /// Classifies `frame` into `mask` ([`FOREGROUND`], [`SHADOW`] or 0).
    /// Both must have the model's size. [`learn`](Self::learn) from the
    /// same frame and raw mask must follow before the next classification.
    fn classify(&mut self, frame: &Planes, mask: &mut GrayImage) -> Result<(), VisionError>;
    /// Updates the model from `frame` and its raw classification `mask`
    /// (only where it is 0). Apart from classifying, so that the update can
    /// wait until the frame's estimate is out.
    fn learn(&mut self, frame: &Planes, mask: &GrayImage) -> Result<(), VisionError>;
    /// Sum over the channels of a background value of each of `pixels`
    /// (increasing indices), into `out` (the gain compensation's
    /// references; one call, so the model's layout is walked once).
    fn references(&self, pixels: &[u32], out: &mut Vec<u32>);
    /// Both steps.
    fn apply(&mut self, frame: &Planes, mask: &mut GrayImage) -> Result<(), VisionError> {
        self.classify(frame, mask)?;
        self.learn(frame, mask)
    }
}

/// The configured subtractor for `camera`, initialised from `init` (an
/// arm-free background frame, or the first frame of the sequence).
pub fn build(cfg: &Config, camera: usize, init: &Planes) -> Box<dyn Subtractor> {
    let v = &cfg.vision;
    match v.subtractor {
        SubtractorKind::Vibe => {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.vibe);
            // One independent stream per camera: 2^128 draws apart.
            for _ in 0..camera {
                rng.jump();
            }
            Box::new(Vibe::new(&v.vibe, &v.shadow, init, rng))
        }
        SubtractorKind::Gaussian => Box::new(RunningGaussian::new(&v.gaussian, &v.shadow, init)),
    }
}

/// `Ok` when `img` is `width x height`, else a size error naming `what`.
pub fn check_size(what: &str, img: &GrayImage, width: u32, height: u32) -> Result<(), VisionError> {
    if (img.width(), img.height()) == (width, height) {
        Ok(())
    } else {
        Err(VisionError::size(
            what,
            (width, height),
            (img.width(), img.height()),
        ))
    }
}

/// `Ok` when `frame` is `width x height` with `channels` planes.
pub fn check_planes(
    frame: &Planes,
    width: u32,
    height: u32,
    channels: usize,
) -> Result<(), VisionError> {
    if (frame.width(), frame.height()) != (width, height) {
        return Err(VisionError::size(
            "frame",
            (width, height),
            (frame.width(), frame.height()),
        ));
    }
    if frame.channels() != channels {
        return Err(VisionError::Channels {
            expected: channels,
            actual: frame.channels(),
        });
    }
    Ok(())
}
