//! The 3D panel's messages: `foxglove.PointCloud` (points with packed
//! fields) and `foxglove.SceneUpdate` (entities built of primitives), with
//! only the fields visroad fills; a test checks each against the published
//! descriptor.

use super::{Quaternion, Timestamp, Vector3};

/// `foxglove.Pose`
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Pose {
    #[prost(message, optional, tag = "1")]
    pub position: Option<Vector3>,
    #[prost(message, optional, tag = "2")]
    pub orientation: Option<Quaternion>,
}

impl Pose {
    /// The identity: a frame's own origin and axes.
    pub fn identity() -> Self {
        Self {
            position: Some(Vector3 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }
    }
}

/// `foxglove.PackedElementField`
#[derive(Clone, PartialEq, prost::Message)]
pub struct PackedElementField {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(fixed32, tag = "2")]
    pub offset: u32,
    /// A `NumericType`: 7 is FLOAT32.
    #[prost(int32, tag = "3")]
    pub r#type: i32,
}

/// `PackedElementField.NumericType.FLOAT32`
pub const NUMERIC_FLOAT32: i32 = 7;

/// `foxglove.PointCloud`
#[derive(Clone, PartialEq, prost::Message)]
pub struct PointCloud {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub frame_id: String,
    #[prost(message, optional, tag = "3")]
    pub pose: Option<Pose>,
    #[prost(fixed32, tag = "4")]
    pub point_stride: u32,
    #[prost(message, repeated, tag = "5")]
    pub fields: Vec<PackedElementField>,
    #[prost(bytes = "vec", tag = "6")]
    pub data: Vec<u8>,
}

impl PointCloud {
    /// Points `xyz` (metres) in `frame_id`, packed as three FLOAT32 fields.
    pub fn xyz(t_ns: u64, frame_id: &str, xyz: impl IntoIterator<Item = [f64; 3]>) -> Self {
        let mut data = Vec::new();
        for p in xyz {
            for c in p {
                data.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        let field = |name: &str, offset| PackedElementField {
            name: name.into(),
            offset,
            r#type: NUMERIC_FLOAT32,
        };
        Self {
            timestamp: Some(Timestamp::from_ns(t_ns)),
            frame_id: frame_id.into(),
            pose: Some(Pose::identity()),
            point_stride: 12,
            fields: vec![field("x", 0), field("y", 4), field("z", 8)],
            data,
        }
    }
}

/// `foxglove.Point3`: the same fields, numbers and types as
/// `foxglove.Vector3` (the test checks both), so the same struct.
pub type Point3 = Vector3;

/// `foxglove.Color`, each channel in 0..=1.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Color {
    #[prost(double, tag = "1")]
    pub r: f64,
    #[prost(double, tag = "2")]
    pub g: f64,
    #[prost(double, tag = "3")]
    pub b: f64,
    #[prost(double, tag = "4")]
    pub a: f64,
}

/// `foxglove.SpherePrimitive`
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct SpherePrimitive {
    #[prost(message, optional, tag = "1")]
    pub pose: Option<Pose>,
    /// Diameters along each axis.
    #[prost(message, optional, tag = "2")]
    pub size: Option<Vector3>,
    #[prost(message, optional, tag = "3")]
    pub color: Option<Color>,
}

/// `foxglove.LinePrimitive`
#[derive(Clone, PartialEq, prost::Message)]
pub struct LinePrimitive {
    /// 0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST.
    #[prost(int32, tag = "1")]
    pub r#type: i32,
    #[prost(message, optional, tag = "2")]
    pub pose: Option<Pose>,
    /// Metres, unless `scale_invariant` (then pixels).
    #[prost(double, tag = "3")]
    pub thickness: f64,
    #[prost(bool, tag = "4")]
    pub scale_invariant: bool,
    #[prost(message, repeated, tag = "5")]
    pub points: Vec<Point3>,
    #[prost(message, optional, tag = "6")]
    pub color: Option<Color>,
}

/// `foxglove.SceneEntity` (the primitives visroad draws with).
#[derive(Clone, PartialEq, prost::Message)]
pub struct SceneEntity {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub frame_id: String,
    #[prost(string, tag = "3")]
    pub id: String,
    #[prost(message, repeated, tag = "9")]
    pub spheres: Vec<SpherePrimitive>,
    #[prost(message, repeated, tag = "11")]
    pub lines: Vec<LinePrimitive>,
}

/// `foxglove.SceneUpdate` (entities added or replaced; no deletions).
#[derive(Clone, PartialEq, prost::Message)]
pub struct SceneUpdate {
    #[prost(message, repeated, tag = "2")]
    pub entities: Vec<SceneEntity>,
}
