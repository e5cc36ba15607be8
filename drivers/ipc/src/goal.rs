//! Validation of goal requests. Any process of the same user can send
//! anything, so every field and length is checked before the daemon looks
//! at the payload; what passes is a [`ValidGoal`] that borrows the checked
//! image bytes.

use crate::codes::{GoalKind, PixelCode, RejectReason};
use crate::messages::{GoalRequestHeader, ImageDesc};
use crate::{MAX_JOINTS, PROTOCOL_VERSION};

/// What the daemon accepts.
#[derive(Debug, Clone, Copy)]
pub struct GoalLimits {
    /// Learned joints the model predicts (joint goals must give exactly these).
    pub n_joints: usize,
    /// Camera frame size every goal image must have.
    pub width: u32,
    pub height: u32,
    /// Largest compressed (MJPEG) image accepted, in bytes.
    pub max_compressed_len: usize,
}

/// A goal whose header and payload are consistent.
#[derive(Debug, Clone, PartialEq)]
pub enum ValidGoal<'a> {
    Joints(Vec<f64>),
    Images {
        format: [PixelCode; 2],
        cam0: &'a [u8],
        cam1: &'a [u8],
    },
}

/// Checks `header` and `payload` against `limits`; the error carries the
/// reject reason and a message naming the bad field.
pub fn validate_goal<'a>(
    header: &GoalRequestHeader,
    payload: &'a [u8],
    limits: &GoalLimits,
) -> Result<ValidGoal<'a>, (RejectReason, String)> {
    let bad = |m: String| Err((RejectReason::BadRequest, m));
    if header.protocol_version != PROTOCOL_VERSION {
        return bad(format!(
            "protocol_version {} is not supported (expected {PROTOCOL_VERSION})",
            header.protocol_version
        ));
    }
    match GoalKind::try_from(header.kind) {
        Err(k) => bad(format!("kind {k} is neither Images (1) nor Joints (2)")),
        Ok(GoalKind::Joints) => {
            let n = header.n_joints as usize;
            if n != limits.n_joints || n > MAX_JOINTS {
                return bad(format!("n_joints {n}: expected {}", limits.n_joints));
            }
            if !payload.is_empty() {
                return bad(format!(
                    "a joint goal carries no image bytes, got {}",
                    payload.len()
                ));
            }
            let q = header.goal_deg[..n].to_vec();
            if q.iter().any(|v| !v.is_finite()) {
                return bad("goal_deg holds a non-finite angle".into());
            }
            Ok(ValidGoal::Joints(q))
        }
        Ok(GoalKind::Images) => {
            let mut lens = [0usize; 2];
            let mut format = [PixelCode::Gray8; 2];
            for (c, d) in header.images.iter().enumerate() {
                let (f, len) =
                    check_image(c, d, limits).map_err(|m| (RejectReason::BadRequest, m))?;
                format[c] = f;
                lens[c] = len;
            }
            let total = lens[0] + lens[1];
            if payload.len() != total {
                return bad(format!(
                    "payload has {} bytes, but the image headers declare {} + {} = {total}",
                    payload.len(),
                    lens[0],
                    lens[1]
                ));
            }
            let (cam0, cam1) = payload.split_at(lens[0]);
            Ok(ValidGoal::Images { format, cam0, cam1 })
        }
    }
}

fn check_image(c: usize, d: &ImageDesc, limits: &GoalLimits) -> Result<(PixelCode, usize), String> {
    let format = PixelCode::try_from(d.pixel_format).map_err(|f| {
        format!("images[{c}].pixel_format {f} is unknown (1 gray8, 2 rgb8, 3 yuyv, 4 mjpeg)")
    })?;
    if (d.width, d.height) != (limits.width, limits.height) {
        return Err(format!(
            "images[{c}] is {}x{}, expected {}x{}",
            d.width, d.height, limits.width, limits.height
        ));
    }
    let px = d.width as usize * d.height as usize;
    let len = d.byte_len as usize;
    let expected = match format {
        PixelCode::Gray8 => Some(px),
        PixelCode::Rgb8 => Some(px * 3),
        PixelCode::Yuyv => Some(px * 2),
        PixelCode::Mjpeg => None,
    };
    match expected {
        Some(e) if e != len => Err(format!(
            "images[{c}] byte_len {len} does not match {}x{} {}: expected {e}",
            d.width,
            d.height,
            format.name()
        )),
        None if len == 0 || len > limits.max_compressed_len => Err(format!(
            "images[{c}] MJPEG byte_len {len} outside 1..={}",
            limits.max_compressed_len
        )),
        _ => Ok((format, len)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: GoalLimits = GoalLimits {
        n_joints: 3,
        width: 4,
        height: 2,
        max_compressed_len: 100,
    };

    fn image_header(f0: PixelCode, l0: u32, f1: PixelCode, l1: u32) -> GoalRequestHeader {
        GoalRequestHeader {
            protocol_version: PROTOCOL_VERSION,
            kind: GoalKind::Images as u32,
            request_id: 7,
            images: [
                ImageDesc {
                    width: 4,
                    height: 2,
                    pixel_format: f0 as u32,
                    byte_len: l0,
                },
                ImageDesc {
                    width: 4,
                    height: 2,
                    pixel_format: f1 as u32,
                    byte_len: l1,
                },
            ],
            ..Default::default()
        }
    }

    #[test]
    fn consistent_image_goal_is_split_into_its_images() {
        let payload: Vec<u8> = (0..8 + 24).map(|v| v as u8).collect();
        let h = image_header(PixelCode::Gray8, 8, PixelCode::Rgb8, 24);
        match validate_goal(&h, &payload, &LIMITS).unwrap() {
            ValidGoal::Images { format, cam0, cam1 } => {
                assert_eq!(format, [PixelCode::Gray8, PixelCode::Rgb8]);
                assert_eq!(cam0, &payload[..8]);
                assert_eq!(cam1, &payload[8..]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn inconsistent_requests_are_bad_requests_naming_the_field() {
        let payload = vec![0u8; 16];
        let cases: Vec<(GoalRequestHeader, &str)> = vec![
            (
                GoalRequestHeader {
                    protocol_version: 9,
                    ..image_header(PixelCode::Gray8, 8, PixelCode::Gray8, 8)
                },
                "protocol_version",
            ),
            (
                GoalRequestHeader {
                    kind: 3,
                    ..image_header(PixelCode::Gray8, 8, PixelCode::Gray8, 8)
                },
                "kind 3",
            ),
            (
                image_header(PixelCode::Gray8, 8, PixelCode::Gray8, 9),
                "images[1] byte_len 9",
            ),
            (
                image_header(PixelCode::Gray8, 8, PixelCode::Yuyv, 8),
                "expected 16",
            ),
            (
                image_header(PixelCode::Mjpeg, 0, PixelCode::Gray8, 8),
                "MJPEG byte_len 0",
            ),
            (
                image_header(PixelCode::Mjpeg, 4, PixelCode::Gray8, 8),
                "payload has 16 bytes",
            ),
        ];
        for (h, needle) in cases {
            let (reason, msg) = validate_goal(&h, &payload, &LIMITS).unwrap_err();
            assert_eq!(reason, RejectReason::BadRequest);
            assert!(msg.contains(needle), "{needle}: {msg}");
        }
        let mut h = image_header(PixelCode::Gray8, 8, PixelCode::Gray8, 8);
        h.images[0].pixel_format = 42;
        assert!(
            validate_goal(&h, &payload, &LIMITS)
                .unwrap_err()
                .1
                .contains("pixel_format 42")
        );
        h = image_header(PixelCode::Gray8, 8, PixelCode::Gray8, 8);
        h.images[1].width = 5;
        assert!(
            validate_goal(&h, &payload, &LIMITS)
                .unwrap_err()
                .1
                .contains("images[1] is 5x2")
        );
    }

    #[test]
    fn joint_goals_need_the_right_count_and_finite_angles() {
        let mut h = GoalRequestHeader {
            protocol_version: PROTOCOL_VERSION,
            kind: GoalKind::Joints as u32,
            n_joints: 3,
            goal_deg: [10.0, 20.0, -30.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(
            validate_goal(&h, &[], &LIMITS).unwrap(),
            ValidGoal::Joints(vec![10.0, 20.0, -30.0])
        );
        assert!(validate_goal(&h, &[1], &LIMITS).is_err());
        h.goal_deg[1] = f64::NAN;
        assert!(
            validate_goal(&h, &[], &LIMITS)
                .unwrap_err()
                .1
                .contains("non-finite")
        );
        h.n_joints = 7;
        assert!(
            validate_goal(&h, &[], &LIMITS)
                .unwrap_err()
                .1
                .contains("n_joints 7")
        );
    }
}
