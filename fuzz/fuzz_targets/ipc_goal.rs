//! The daemon's check of a goal request (`visroad_ipc::validate_goal`): a
//! header made of the input's first bytes, field by field, and the rest as
//! the payload, against small frame limits. Nothing may panic, and an
//! accepted image goal's two images cover the payload exactly. (The MJPEG
//! decode an image goal then goes through is the `mjpeg` target.)

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad_fuzz::Fields;
use visroad_ipc::{GoalLimits, GoalRequestHeader, ImageDesc, MAX_JOINTS, ValidGoal, validate_goal};

const LIMITS: GoalLimits = GoalLimits {
    n_joints: 3,
    width: 8,
    height: 6,
    max_compressed_len: 4096,
};

fn header(f: &mut Fields<'_>) -> GoalRequestHeader {
    let mut h = GoalRequestHeader {
        protocol_version: f.u32(),
        kind: f.u32(),
        request_id: f.u64(),
        n_joints: f.u32(),
        _reserved: f.u32(),
        ..Default::default()
    };
    for g in h.goal_deg.iter_mut().take(MAX_JOINTS) {
        *g = f.f64();
    }
    for d in &mut h.images {
        *d = ImageDesc {
            width: f.u32(),
            height: f.u32(),
            pixel_format: f.u32(),
            byte_len: f.u32(),
        };
    }
    h
}

fuzz_target!(|data: &[u8]| {
    // The header is 24 + 8 * MAX_JOINTS + 32 bytes; short inputs read zeros.
    let header_len = 24 + 8 * MAX_JOINTS + 32;
    let (head, payload) = data.split_at(data.len().min(header_len));
    let h = header(&mut Fields(head));
    if let Ok(ValidGoal::Images { cam0, cam1, .. }) = validate_goal(&h, payload, &LIMITS) {
        // What the daemon relies on: the two images split the payload exactly.
        assert_eq!(cam0.len() + cam1.len(), payload.len());
    }
});
