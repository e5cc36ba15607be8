//! The interface every background subtractor implements, and the choice
//! between them that `vision.subtractor` makes.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::GrayImage;

use super::VisionError;
use super::gaussian::RunningGaussian;
use super::vibe::Vibe;
use crate::config::{Config, SubtractorKind};

/// A per-camera background model.
pub trait Subtractor: Send {
    /// Classifies `frame` into `mask` (255 foreground, 0 background). Both
    /// must have the model's size. [`learn`](Self::learn) from the same
    /// frame and raw mask must follow before the next classification.
    fn classify(&mut self, frame: &GrayImage, mask: &mut GrayImage) -> Result<(), VisionError>;
    /// Updates the model from `frame` and its raw classification `mask`.
    /// Apart from classifying, so that the update can wait until the
    /// frame's estimate is out.
    fn learn(&mut self, frame: &GrayImage, mask: &GrayImage) -> Result<(), VisionError>;
    /// Both steps.
    fn apply(&mut self, frame: &GrayImage, mask: &mut GrayImage) -> Result<(), VisionError> {
        self.classify(frame, mask)?;
        self.learn(frame, mask)
    }
}

/// The configured subtractor for `camera`, initialised from `init` (an
/// arm-free background frame, or the first frame of the sequence).
pub fn build(cfg: &Config, camera: usize, init: &GrayImage) -> Box<dyn Subtractor> {
    match cfg.vision.subtractor {
        SubtractorKind::Vibe => {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seeds.vibe);
            // One independent stream per camera: 2^128 draws apart.
            for _ in 0..camera {
                rng.jump();
            }
            Box::new(Vibe::new(&cfg.vision.vibe, init, rng))
        }
        SubtractorKind::Gaussian => Box::new(RunningGaussian::new(&cfg.vision.gaussian, init)),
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
