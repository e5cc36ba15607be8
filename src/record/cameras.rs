//! The cameras as Foxglove places them: each camera's intrinsics
//! (`foxglove.CameraCalibration`, frame `camN`) and its pose in the world
//! (`world` to `camN` in the optical convention: x right, y down, z
//! forward), from the configuration. Recordings and the live view send
//! the same messages.

use super::foxglove::{
    CameraCalibration, FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3,
};
use crate::config::CameraConfig;

/// Every camera's calibration, and their poses as one transform message.
pub fn camera_messages(
    t_ns: u64,
    cameras: &[CameraConfig],
) -> (Vec<CameraCalibration>, FrameTransforms) {
    let timestamp = Some(Timestamp::from_ns(t_ns));
    let mut calibrations = Vec::new();
    let mut transforms = Vec::new();
    for (cam, c) in cameras.iter().enumerate() {
        let p = crate::sim::pinhole::Pinhole::new(c);
        let (f, cx, cy) = (p.focal, p.cx, p.cy);
        calibrations.push(CameraCalibration {
            timestamp,
            frame_id: format!("cam{cam}"),
            width: p.width,
            height: p.height,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: vec![f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: vec![f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        });
        let axes = nalgebra::Matrix3::from_columns(&[p.right, p.down, p.forward]);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(axes),
        );
        transforms.push(FrameTransform {
            timestamp,
            parent_frame_id: "world".into(),
            child_frame_id: format!("cam{cam}"),
            translation: Some(Vector3 {
                x: p.origin.x,
                y: p.origin.y,
                z: p.origin.z,
            }),
            rotation: Some(Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            }),
        });
    }
    (calibrations, FrameTransforms { transforms })
}
