//! The unencumbered subtractor: one running Gaussian per pixel (the running
//! average of Wren et al., "Pfinder", 1997), updated only where the pixel is
//! background so the arm does not bleed into its own model.
//!
//! In C channels each pixel has a mean per channel and one variance shared
//! by them (as OpenCV's MOG2 keeps per component). A pixel is foreground
//! when Σ(x - μ)² > k² · C · max(σ², σ_min²): the same k standard deviations
//! per channel as in gray. Background pixels move μ and σ² towards the new
//! value by the learning rate α. In colour, a foreground pixel that the
//! mean explains as shadow ([`super::shadow`]) is marked as such.

use visroad_camera::GrayImage;

use super::VisionError;
use super::planes::Planes;
use super::shadow::ShadowTest;
use super::subtractor::{FOREGROUND, SHADOW, Subtractor, check_planes, check_size};
use crate::config::{GaussianConfig, ShadowConfig};

pub struct RunningGaussian {
    width: u32,
    height: u32,
    channels: usize,
    /// One plane of means per channel, like [`Planes`].
    mean: Vec<f32>,
    var: Vec<f32>,
    alpha: f32,
    k2: f32,
    min_var: f32,
    shadow: Option<ShadowTest>,
}

impl RunningGaussian {
    /// Means from `init`, every variance `init_sigma²`.
    pub fn new(params: &GaussianConfig, shadow: &ShadowConfig, init: &Planes) -> Self {
        let channels = init.channels();
        Self {
            width: init.width(),
            height: init.height(),
            channels,
            mean: init.data().iter().map(|&p| p as f32).collect(),
            var: vec![(params.init_sigma * params.init_sigma) as f32; init.len()],
            alpha: params.learning_rate as f32,
            k2: (params.threshold_sigma * params.threshold_sigma) as f32 * channels as f32,
            min_var: (params.min_sigma * params.min_sigma) as f32,
            shadow: (shadow.enabled && channels == 3).then(|| ShadowTest::new(shadow)),
        }
    }

    fn classify_planes<const C: usize>(&mut self, frame: &Planes, mask: &mut [u8]) {
        let n = frame.len();
        let (alpha, k2, min_var) = (self.alpha, self.k2, self.min_var);
        let x: [&[u8]; C] = std::array::from_fn(|c| frame.plane(c));
        let mut means: Vec<&mut [f32]> = self.mean.chunks_exact_mut(n).collect();
        let mean: &mut [&mut [f32]; C] = (&mut means[..]).try_into().expect("C planes");
        for i in 0..n {
            let mut d = [0f32; C];
            let mut d2 = 0.0;
            for c in 0..C {
                d[c] = x[c][i] as f32 - mean[c][i];
                d2 += d[c] * d[c];
            }
            let var = &mut self.var[i];
            let fg = d2 > k2 * var.max(min_var);
            // Selects rather than branches, so the loop vectorises.
            let a = if fg { 0.0 } else { alpha };
            for c in 0..C {
                mean[c][i] += a * d[c];
            }
            *var += a * (d2 / C as f32 - *var);
            mask[i] = if fg { FOREGROUND } else { 0 };
        }
        if let Some(test) = &self.shadow {
            for i in 0..n {
                if mask[i] == FOREGROUND {
                    let xs: [u8; 3] = std::array::from_fn(|c| x[c % C][i]);
                    let b: [u8; 3] = std::array::from_fn(|c| mean[c % C][i] as u8);
                    if test.explains(xs, b) {
                        mask[i] = SHADOW;
                    }
                }
            }
        }
    }
}

impl Subtractor for RunningGaussian {
    /// The update is a select in the same vectorised pass (cheaper fused
    /// than deferred), so it happens here and `learn` has nothing left.
    fn classify(&mut self, frame: &Planes, mask: &mut GrayImage) -> Result<(), VisionError> {
        check_planes(frame, self.width, self.height, self.channels)?;
        check_size("mask buffer", mask, self.width, self.height)?;
        match self.channels {
            1 => self.classify_planes::<1>(frame, mask.pixels_mut()),
            _ => self.classify_planes::<3>(frame, mask.pixels_mut()),
        }
        Ok(())
    }

    fn learn(&mut self, _frame: &Planes, _mask: &GrayImage) -> Result<(), VisionError> {
        Ok(())
    }

    fn references(&self, step: usize, out: &mut Vec<u32>) {
        let n = self.var.len();
        out.clear();
        out.extend((0..n).step_by(step).map(|pixel| {
            (0..self.channels)
                .map(|c| self.mean[c * n + pixel] as u32)
                .sum::<u32>()
        }));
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

    fn gray(v: &[u8]) -> Planes {
        Planes::from_gray(&GrayImage::from_vec(v.len() as u32, 1, v.to_vec()).unwrap())
    }

    #[test]
    fn follows_slow_change_flags_jumps_and_freezes_under_foreground() {
        let bg = gray(&[100; 4]);
        let mut g = RunningGaussian::new(&params(), &ShadowConfig::default(), &bg);
        let mut mask = GrayImage::new(4, 1);
        // A slow ramp is followed.
        for v in 100..130u8 {
            g.apply(&gray(&[v; 4]), &mut mask).unwrap();
            assert_eq!(mask.nonzero_fraction(), 0.0, "value {v}");
        }
        let before = g.mean[0];
        let jump = gray(&[129, 200, 129, 20]);
        g.apply(&jump, &mut mask).unwrap();
        assert_eq!(mask.pixels(), &[0, 255, 0, 255]);
        assert_eq!(
            g.mean[1], before,
            "a foreground pixel leaves its model alone"
        );
    }

    #[test]
    fn in_colour_a_hue_change_is_foreground_and_a_shadow_is_not() {
        // Three pixels of one orange wall, as planes R, G, B.
        let mut bg = Planes::new(3, 1, 3);
        bg.data_mut()
            .copy_from_slice(&[200, 200, 200, 130, 130, 130, 60, 60, 60]);
        let mut g = RunningGaussian::new(&params(), &ShadowConfig::default(), &bg);
        // The wall; a grey of its luma; the wall at 60 % light.
        let mut frame = Planes::new(3, 1, 3);
        frame
            .data_mut()
            .copy_from_slice(&[201, 142, 120, 129, 142, 78, 61, 142, 36]);
        let mut mask = GrayImage::new(3, 1);
        g.classify(&frame, &mut mask).unwrap();
        assert_eq!(mask.pixels(), &[0, FOREGROUND, SHADOW]);
    }
}
