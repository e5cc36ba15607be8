//! Pinhole cameras built from a position, a look-at point and a focal
//! length, with the image's v axis pointing down and world z up.

use nalgebra::{Point3, Vector3};

use crate::config::CameraConfig;

/// A camera's pose and intrinsics.
#[derive(Debug, Clone)]
pub struct Pinhole {
    pub origin: Point3<f64>,
    pub forward: Vector3<f64>,
    pub right: Vector3<f64>,
    pub down: Vector3<f64>,
    pub focal: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: u32,
    pub height: u32,
}

impl Pinhole {
    /// From a validated camera entry (position differs from look-at and the
    /// axis is not vertical).
    pub fn new(c: &CameraConfig) -> Self {
        let origin = Point3::from(c.position_m);
        let forward = (Point3::from(c.look_at_m) - origin).normalize();
        let right = forward.cross(&Vector3::z()).normalize();
        let down = forward.cross(&right);
        Self {
            origin,
            forward,
            right,
            down,
            focal: c.focal_px,
            cx: c.width as f64 / 2.0,
            cy: c.height as f64 / 2.0,
            width: c.width,
            height: c.height,
        }
    }

    /// Unit ray direction through the centre of pixel (u, v).
    pub fn ray(&self, u: u32, v: u32) -> Vector3<f64> {
        let x = u as f64 + 0.5 - self.cx;
        let y = v as f64 + 0.5 - self.cy;
        (self.forward * self.focal + self.right * x + self.down * y).normalize()
    }

    /// Image position (u, v) and depth along the optical axis of a world point.
    pub fn project(&self, p: &Point3<f64>) -> (f64, f64, f64) {
        let d = p - self.origin;
        let z = d.dot(&self.forward);
        (
            self.cx + self.focal * d.dot(&self.right) / z,
            self.cy + self.focal * d.dot(&self.down) / z,
            z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn look_at_projects_to_the_centre_and_rays_invert_projection() {
        let cfg = Config::embedded().unwrap();
        for cam in &cfg.cameras {
            let p = Pinhole::new(cam);
            let (u, v, z) = p.project(&Point3::from(cam.look_at_m));
            assert!((u - p.cx).abs() < 1e-9 && (v - p.cy).abs() < 1e-9 && z > 0.0);
            let ray = p.ray(100, 400);
            let (u, v, _) = p.project(&(p.origin + ray * 3.0));
            assert!((u - 100.5).abs() < 1e-9 && (v - 400.5).abs() < 1e-9);
            // World up is image up.
            let (_, v_hi, _) = p.project(&Point3::new(0.0, 0.0, 1.0));
            let (_, v_lo, _) = p.project(&Point3::new(0.0, 0.0, 0.0));
            assert!(v_hi < v_lo);
        }
    }
}
