//! What the live view draws: camera images shrunk and compressed, the
//! silhouettes, the arm as a line through its joints (the controller's
//! reading and the cameras' estimate side by side) and the roadmap's nodes
//! as the tool-tip positions they stand for.

use prost::Message as _;
use visroad_camera::{Frame, GrayImage};

use crate::config::ArmConfig;
use crate::imageio::ImageFile as _;
use crate::kinematics::forward;
use crate::plan::Roadmap;
use crate::record::foxglove::{
    Color, CompressedImage, LinePrimitive, Point3, PointCloud, Pose, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3,
};

/// The world frame every 3D message is drawn in.
pub const WORLD: &str = "world";

/// `pixels` (`channels` bytes per pixel, `w` x `h`) shrunk by `k`: the
/// mean of each k x k block (partial blocks at the edges dropped).
pub fn shrink(pixels: &[u8], (w, h): (u32, u32), channels: usize, k: u32) -> (Vec<u8>, (u32, u32)) {
    let (ow, oh) = ((w / k).max(1), (h / k).max(1));
    if k == 1 {
        return (pixels.to_vec(), (w, h));
    }
    let (k, w) = (k as usize, w as usize);
    let mut out = Vec::with_capacity(ow as usize * oh as usize * channels);
    for oy in 0..oh as usize {
        for ox in 0..ow as usize {
            for c in 0..channels {
                let mut sum = 0u32;
                for y in oy * k..(oy + 1) * k {
                    let row = y * w * channels;
                    for x in ox * k..(ox + 1) * k {
                        sum += u32::from(*pixels.get(row + x * channels + c).unwrap_or(&0));
                    }
                }
                out.push((sum / (k * k) as u32) as u8);
            }
        }
    }
    (out, (ow, oh))
}

/// Camera `cam`'s frame as a shrunk JPEG (`foxglove.CompressedImage`).
pub fn camera_image(cam: usize, frame: &Frame, scale: u32, quality: u8) -> Result<Vec<u8>, String> {
    let pic = crate::vision::to_picture(frame).map_err(|e| e.to_string())?;
    let (size, rgb, pixels) = pic.layout();
    let (small, size) = shrink(pixels, size, if rgb { 3 } else { 1 }, scale);
    let data = crate::imageio::encode_jpeg(size, rgb, &small, quality)?;
    Ok(CompressedImage {
        timestamp: Some(Timestamp::from_ns(frame.t_ns)),
        frame_id: format!("cam{cam}"),
        data,
        format: "jpeg".into(),
    }
    .encode_to_vec())
}

/// Camera `cam`'s silhouette, shrunk, as a PNG (`foxglove.CompressedImage`):
/// lossless, and masks compress to a few kilobytes.
pub fn silhouette(cam: usize, t_ns: u64, mask: &GrayImage, scale: u32) -> Result<Vec<u8>, String> {
    let (small, size) = shrink(mask.pixels(), (mask.width(), mask.height()), 1, scale);
    Ok(CompressedImage {
        timestamp: Some(Timestamp::from_ns(t_ns)),
        frame_id: format!("cam{cam}"),
        data: crate::imageio::encode_png(size, false, &small)?,
        format: "png".into(),
    }
    .encode_to_vec())
}

fn point(p: nalgebra::Point3<f64>) -> Point3 {
    Point3 {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// The arm at every-axis angles `q_deg` as entity `id`: a line base to
/// tool tip through the joints, a sphere at each joint.
fn arm_entity(arm: &ArmConfig, t_ns: u64, id: &str, q_deg: &[f64], color: Color) -> SceneEntity {
    let pose = forward(arm, q_deg);
    let joints = [pose.base, pose.shoulder, pose.elbow, pose.wrist, pose.tip].map(point);
    let d = 0.06;
    SceneEntity {
        timestamp: Some(Timestamp::from_ns(t_ns)),
        frame_id: WORLD.into(),
        id: id.into(),
        spheres: joints
            .iter()
            .map(|p| SpherePrimitive {
                pose: Some(Pose {
                    position: Some(*p),
                    ..Pose::identity()
                }),
                size: Some(Vector3 { x: d, y: d, z: d }),
                color: Some(color),
            })
            .collect(),
        lines: vec![LinePrimitive {
            r#type: 0,
            pose: Some(Pose::identity()),
            thickness: 0.03,
            scale_invariant: false,
            points: joints.to_vec(),
            color: Some(color),
        }],
    }
}

/// The controller's arm (every axis, `foxglove.SceneUpdate`), solid.
pub fn controller_arm(arm: &ArmConfig, t_ns: u64, q_deg: &[f64]) -> Vec<u8> {
    let grey = Color {
        r: 0.85,
        g: 0.85,
        b: 0.9,
        a: 1.0,
    };
    SceneUpdate {
        entities: vec![arm_entity(arm, t_ns, "arm", q_deg, grey)],
    }
    .encode_to_vec()
}

/// The arm where the cameras see it (learned joints `learned_deg`, the
/// rest at their fixed angles), translucent.
pub fn estimated_arm(arm: &ArmConfig, t_ns: u64, learned_deg: &[f64]) -> Vec<u8> {
    let orange = Color {
        r: 1.0,
        g: 0.55,
        b: 0.1,
        a: 0.6,
    };
    let q = arm.full_joints(learned_deg);
    SceneUpdate {
        entities: vec![arm_entity(arm, t_ns, "estimate", &q, orange)],
    }
    .encode_to_vec()
}

/// Every roadmap node as the tool-tip position it stands for (`foxglove.PointCloud`).
pub fn roadmap_cloud(arm: &ArmConfig, t_ns: u64, roadmap: &Roadmap) -> Vec<u8> {
    let tips = (0..roadmap.len() as u32).map(|i| {
        let p = forward(arm, &arm.full_joints(roadmap.node(i))).tip;
        [p.x, p.y, p.z]
    });
    PointCloud::xyz(t_ns, WORLD, tips).encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrink_averages_blocks_per_channel() {
        // 4x2 RGB: left 2x2 block all (10, 20, 30), right block (0, 0, 100) and (0, 0, 0).
        let mut px = Vec::new();
        for _ in 0..2 {
            px.extend_from_slice(&[10, 20, 30, 10, 20, 30, 0, 0, 100, 0, 0, 0]);
        }
        let (out, size) = shrink(&px, (4, 2), 3, 2);
        assert_eq!(size, (2, 1));
        assert_eq!(out, vec![10, 20, 30, 0, 0, 50]);
        assert_eq!(shrink(&px, (4, 2), 3, 1).0, px);
    }

    #[test]
    fn the_arm_is_drawn_from_base_to_tip() {
        let cfg = crate::config::Config::embedded().unwrap();
        let q = vec![0.0; cfg.arm.joints.len()];
        let msg = SceneUpdate::decode(controller_arm(&cfg.arm, 1, &q).as_slice()).unwrap();
        let line = &msg.entities[0].lines[0];
        assert_eq!(line.points.len(), 5);
        // All zero is READY: straight up, so the tip is the highest point.
        let l = &cfg.arm.links;
        let top = l.base_m + l.upper_arm_m + l.forearm_m + l.tool_m;
        assert!(
            (line.points[4].z - top).abs() < 1e-9,
            "{:?}",
            line.points[4]
        );
        assert_eq!(msg.entities[0].spheres.len(), 5);
    }
}
