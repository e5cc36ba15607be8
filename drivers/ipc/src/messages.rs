//! The fixed-layout message types. Each is `#[repr(C)]`, holds no pointers,
//! and has an explicit cross-binary type name, so a client built apart from
//! the daemon connects as long as both use this crate's version.
//!
//! Angles are degrees; times are monotonic nanoseconds; enums travel as
//! their `u32` codes (see `codes`).

use iceoryx2::prelude::ZeroCopySend;

use crate::MAX_JOINTS;

/// One joint-angle estimate from a frame pair (`visroad/v1/estimate`).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("visroad.Estimate.v1")]
#[repr(C)]
pub struct EstimateMsg {
    /// Counts estimates since the daemon started.
    pub seq: u64,
    /// Learned joints in use (≤ MAX_JOINTS); later slots are zero.
    pub n_joints: u32,
    pub _reserved: u32,
    pub angles_deg: [f64; MAX_JOINTS],
    /// Predictive standard deviation per joint.
    pub sigma_deg: [f64; MAX_JOINTS],
    /// Capture times of the pair's frames.
    pub t_cam0_ns: u64,
    pub t_cam1_ns: u64,
    /// From the later frame's capture to this estimate's publication.
    pub latency_ns: u64,
}

/// Size and format of one goal image in a request payload.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("visroad.ImageDesc.v1")]
#[repr(C)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    /// A [`crate::PixelCode`].
    pub pixel_format: u32,
    /// Bytes of this image in the payload.
    pub byte_len: u32,
}

/// Header of a goal request (`visroad/v1/goal`). The payload is cam0's
/// image bytes followed by cam1's (empty for a joint goal).
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("visroad.GoalRequestHeader.v1")]
#[repr(C)]
pub struct GoalRequestHeader {
    /// Must equal [`crate::PROTOCOL_VERSION`].
    pub protocol_version: u32,
    /// A [`crate::GoalKind`].
    pub kind: u32,
    /// Chosen by the client; echoed in every response.
    pub request_id: u64,
    /// Joints given in `goal_deg` (joint goals).
    pub n_joints: u32,
    pub _reserved: u32,
    pub goal_deg: [f64; MAX_JOINTS],
    /// cam0 and cam1 (image goals).
    pub images: [ImageDesc; 2],
}

/// Bytes of a [`ReasonText`]'s text: with its length, 192 bytes, a multiple
/// of 8, so that no padding hides in the messages that carry it.
pub const REASON_TEXT_BYTES: usize = 188;

/// A short UTF-8 text in a fixed buffer: why a goal was refused or
/// aborted, why a camera's view is not trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("visroad.ReasonText.v1")]
#[repr(C)]
pub struct ReasonText {
    /// Length of the text in `bytes` (0: none).
    pub len: u32,
    pub bytes: [u8; REASON_TEXT_BYTES],
}

impl Default for ReasonText {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; REASON_TEXT_BYTES],
        }
    }
}

impl ReasonText {
    /// `text`, cut at a character boundary to fit.
    pub fn new(text: &str) -> Self {
        let mut t = Self::default();
        t.len = copy_cut(text, &mut t.bytes);
        t
    }

    /// The text, or `None` when there is none or it is not valid UTF-8.
    pub fn get(&self) -> Option<&str> {
        text_of(&self.bytes, self.len)
    }
}

/// Copies `text` into `buf` (zero-filled), cut at a character boundary to
/// fit; returns the bytes copied.
fn copy_cut(text: &str, buf: &mut [u8]) -> u32 {
    let mut end = text.len().min(buf.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    buf.fill(0);
    buf[..end].copy_from_slice(&text.as_bytes()[..end]);
    end as u32
}

/// The first `len` bytes of `buf` as text (a bad length is clamped).
fn text_of(buf: &[u8], len: u32) -> Option<&str> {
    let len = (len as usize).min(buf.len());
    if len == 0 {
        return None;
    }
    std::str::from_utf8(&buf[..len]).ok()
}

/// One step of a goal's life, streamed as responses to its request.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("visroad.GoalResponse.v2")]
#[repr(C)]
pub struct GoalResponse {
    pub request_id: u64,
    /// A [`crate::GoalEvent`].
    pub event: u32,
    /// A [`crate::RejectReason`] (Rejected) or [`crate::AbortReason`] (Aborted); 0 otherwise.
    pub reason: u32,
    pub plan_id: u64,
    pub n_joints: u32,
    /// Waypoints in the plan (Accepted, Progress, Done).
    pub waypoints_total: u32,
    /// Waypoints reached so far (Progress, Done, Aborted).
    pub waypoints_reached: u32,
    pub _reserved: u32,
    /// The goal as the daemon understood it (estimated for image goals).
    pub goal_deg: [f64; MAX_JOINTS],
    pub goal_sigma_deg: [f64; MAX_JOINTS],
    /// The arm's position when this response was sent (controller reading).
    pub position_deg: [f64; MAX_JOINTS],
    /// Why, in words (Rejected, Aborted where the daemon knows more than the code).
    pub detail: ReasonText,
}

/// Request on `visroad/v1/halt`: stop the arm now, abort the current goal.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("visroad.HaltRequest.v1")]
#[repr(C)]
pub struct HaltRequest {
    pub protocol_version: u32,
    pub _reserved: u32,
    pub request_id: u64,
}

/// Reply on `visroad/v1/halt`.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("visroad.HaltResponse.v1")]
#[repr(C)]
pub struct HaltResponse {
    pub request_id: u64,
    /// 1 when the halt reached the controller, 0 when it could not.
    pub halted: u32,
    /// A goal that was aborted by this halt: 1, else 0.
    pub aborted_goal: u32,
}

/// Daemon status (`visroad/v1/status`, history 1 so late joiners see it).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("visroad.Status.v2")]
#[repr(C)]
pub struct StatusMsg {
    pub t_ns: u64,
    /// A [`crate::Mode`].
    pub mode: u32,
    /// A [`crate::ArmState`].
    pub arm_state: u32,
    /// A [`crate::CameraState`].
    pub camera_state: u32,
    /// Length of the UTF-8 text in `last_error` (0: none).
    pub last_error_len: u32,
    pub last_error: [u8; 192],
    /// Per camera: empty while its view is healthy, else why it is disturbed.
    pub views: [ReasonText; 2],
}

impl Default for StatusMsg {
    fn default() -> Self {
        Self {
            t_ns: 0,
            mode: 0,
            arm_state: 0,
            camera_state: 0,
            last_error_len: 0,
            last_error: [0; 192],
            views: [ReasonText::default(); 2],
        }
    }
}

impl StatusMsg {
    /// Sets the error text, cut at a character boundary to fit.
    pub fn set_last_error(&mut self, text: &str) {
        self.last_error_len = copy_cut(text, &mut self.last_error);
    }

    /// The error text, or `None` when there is none or it is not valid UTF-8.
    pub fn last_error(&self) -> Option<&str> {
        text_of(&self.last_error, self.last_error_len)
    }

    /// Why camera `cam`'s view is disturbed, `None` while it is healthy.
    pub fn view_disturbed(&self, cam: usize) -> Option<&str> {
        self.views.get(cam).and_then(ReasonText::get)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_text_is_cut_at_a_character_boundary() {
        let mut s = StatusMsg::default();
        assert_eq!(s.last_error(), None);
        s.set_last_error("controller silent");
        assert_eq!(s.last_error(), Some("controller silent"));
        let long = "é".repeat(200);
        s.set_last_error(&long);
        let got = s.last_error().unwrap();
        assert!(got.len() <= 192 && got.chars().all(|c| c == 'é'));
        s.last_error_len = 999;
        assert!(
            s.last_error().is_some(),
            "a bad length is clamped, not trusted"
        );
        let t = ReasonText::new(&long);
        assert!(t.get().unwrap().len() <= REASON_TEXT_BYTES);
        assert_eq!(ReasonText::default().get(), None);
        s.views[1] = ReasonText::new("covered");
        assert_eq!(
            (s.view_disturbed(0), s.view_disturbed(1)),
            (None, Some("covered"))
        );
        assert_eq!(s.view_disturbed(2), None);
    }

    #[test]
    fn reason_text_round_trips_and_is_cut_at_a_character_boundary() {
        assert_eq!(ReasonText::default().get(), None);
        let why = "joint 1 (shoulder) at 95 deg is outside its limits -90 to 90 deg";
        assert_eq!(ReasonText::new(why).get(), Some(why));
        let long = "é".repeat(150);
        let got = ReasonText::new(&long);
        let text = got.get().unwrap();
        assert!(text.len() <= REASON_TEXT_BYTES && text.chars().all(|c| c == 'é'));
        // Invalid UTF-8 from a foreign sender: no text, never a panic.
        let mut bad = ReasonText::new("ok");
        bad.bytes[1] = 0xff;
        assert_eq!(bad.get(), None);
    }

    #[test]
    fn layouts_are_stable() {
        assert_eq!(
            std::mem::size_of::<GoalResponse>(),
            8 + 4 + 4 + 8 + 4 * 4 + 3 * 48 + 192
        );
        assert_eq!(std::mem::size_of::<ReasonText>(), 192);
        assert_eq!(std::mem::size_of::<ImageDesc>(), 16);
        assert_eq!(
            std::mem::size_of::<GoalRequestHeader>(),
            4 + 4 + 8 + 4 + 4 + 48 + 32
        );
        assert_eq!(std::mem::size_of::<EstimateMsg>(), 8 + 8 + 48 + 48 + 24);
    }

    /// The offsets docs/ipc.md gives clients in other languages.
    #[test]
    fn offsets_are_the_documented_ones() {
        use std::mem::{offset_of, size_of};
        assert_eq!(offset_of!(EstimateMsg, angles_deg), 16);
        assert_eq!(offset_of!(EstimateMsg, latency_ns), 128);
        assert_eq!(size_of::<StatusMsg>(), 600);
        assert_eq!(offset_of!(StatusMsg, last_error), 24);
        assert_eq!(offset_of!(StatusMsg, views), 216);
        assert_eq!(offset_of!(GoalRequestHeader, goal_deg), 24);
        assert_eq!(offset_of!(GoalRequestHeader, images), 72);
        assert_eq!(offset_of!(GoalResponse, goal_deg), 40);
        assert_eq!(offset_of!(GoalResponse, position_deg), 136);
        assert_eq!(offset_of!(GoalResponse, detail), 184);
        assert_eq!(size_of::<GoalResponse>(), 376);
        assert_eq!(
            (size_of::<HaltRequest>(), size_of::<HaltResponse>()),
            (16, 16)
        );
    }
}
