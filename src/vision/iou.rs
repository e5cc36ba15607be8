//! Agreement of a computed silhouette with the ground truth.

use visroad_camera::GrayImage;

/// Intersection over union of the non-zero pixels of two equally sized
/// masks; 1 when both are empty.
pub fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut inter, mut union) = (0usize, 0usize);
    for (&p, &q) in a.pixels().iter().zip(b.pixels()) {
        let (p, q) = (p != 0, q != 0);
        inter += (p && q) as usize;
        union += (p || q) as usize;
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlap_over_union() {
        let a = GrayImage::from_vec(4, 1, vec![255, 255, 0, 0]).unwrap();
        let b = GrayImage::from_vec(4, 1, vec![0, 255, 255, 0]).unwrap();
        assert_eq!(iou(&a, &b), 1.0 / 3.0);
        assert_eq!(iou(&a, &a), 1.0);
        assert_eq!(iou(&GrayImage::new(4, 1), &GrayImage::new(4, 1)), 1.0);
    }
}
