//! The unencumbered subtractor: one running Gaussian per pixel (the running
//! average of Wren et al., "Pfinder", 1997), updated only where the pixel is
//! background so the arm does not bleed into its own model.
//!
//! A pixel is foreground when (x - μ)² > k² · max(σ², σ_min²). Background
//! pixels move μ and σ² towards the new value by the learning rate α.

use visroad_camera::GrayImage;

use super::VisionError;
use super::subtractor::{Subtractor, check_size};
use crate::config::GaussianConfig;

pub struct RunningGaussian {
    width: u32,
    height: u32,
    mean: Vec<f32>,
    var: Vec<f32>,
    alpha: f32,
    k2: f32,
    min_var: f32,
}

impl RunningGaussian {
    /// Means from `init`, every variance `init_sigma²`.
    pub fn new(params: &GaussianConfig, init: &GrayImage) -> Self {
        let n = init.pixels().len();
        Self {
            width: init.width(),
            height: init.height(),
            mean: init.pixels().iter().map(|&p| p as f32).collect(),
            var: vec![(params.init_sigma * params.init_sigma) as f32; n],
            alpha: params.learning_rate as f32,
            k2: (params.threshold_sigma * params.threshold_sigma) as f32,
            min_var: (params.min_sigma * params.min_sigma) as f32,
        }
    }
}

impl Subtractor for RunningGaussian {
    /// The update is a select in the same vectorised pass (cheaper fused
    /// than deferred), so it happens here and `learn` has nothing left.
    fn classify(&mut self, frame: &GrayImage, mask: &mut GrayImage) -> Result<(), VisionError> {
        check_size("frame", frame, self.width, self.height)?;
        check_size("mask buffer", mask, self.width, self.height)?;
        let (alpha, k2, min_var) = (self.alpha, self.k2, self.min_var);
        for (((&x, m), mean), var) in frame
            .pixels()
            .iter()
            .zip(mask.pixels_mut())
            .zip(&mut self.mean)
            .zip(&mut self.var)
        {
            let d = x as f32 - *mean;
            let d2 = d * d;
            let fg = d2 > k2 * var.max(min_var);
            // Selects rather than branches, so the loop vectorises.
            let a = if fg { 0.0 } else { alpha };
            *mean += a * d;
            *var += a * (d2 - *var);
            *m = if fg { 255 } else { 0 };
        }
        Ok(())
    }

    fn learn(&mut self, _frame: &GrayImage, _mask: &GrayImage) -> Result<(), VisionError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> GaussianConfig {
        GaussianConfig {
            learning_rate: 0.1,
            threshold_sigma: 3.0,
            min_sigma: 2.0,
            init_sigma: 6.0,
        }
    }

    #[test]
    fn follows_slow_change_flags_jumps_and_freezes_under_foreground() {
        let bg = GrayImage::from_vec(4, 1, vec![100; 4]).unwrap();
        let mut g = RunningGaussian::new(&params(), &bg);
        let mut mask = GrayImage::new(4, 1);
        // A slow ramp is followed.
        for v in 100..130u8 {
            g.apply(&GrayImage::from_vec(4, 1, vec![v; 4]).unwrap(), &mut mask)
                .unwrap();
            assert_eq!(mask.nonzero_fraction(), 0.0, "value {v}");
        }
        let before = g.mean[0];
        let jump = GrayImage::from_vec(4, 1, vec![129, 200, 129, 20]).unwrap();
        g.apply(&jump, &mut mask).unwrap();
        assert_eq!(mask.pixels(), &[0, 255, 0, 255]);
        assert_eq!(
            g.mean[1], before,
            "a foreground pixel leaves its model alone"
        );
    }
}
