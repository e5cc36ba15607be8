//! The Foxglove message schemas recordings use, protobuf-encoded so that
//! Foxglove opens the files as they are: `foxglove.RawImage`,
//! `foxglove.CompressedImage`, `foxglove.JointStates`,
//! `foxglove.CameraCalibration` and `foxglove.FrameTransforms`; and for
//! the live view's 3D panel `foxglove.PointCloud` and `foxglove.SceneUpdate`
//! ([`scene`]).
//!
//! The schema data of each channel is the published `FileDescriptorSet`,
//! copied unchanged from the `foxglove` crate 0.30.3 (MIT licence,
//! `src/messages/data/`) into this folder. The message structs are written
//! here against the same field numbers and types; a test checks them
//! against the descriptors, so the two cannot drift apart.

mod scene;

pub use scene::{
    Color, LinePrimitive, NUMERIC_FLOAT32, PackedElementField, Point3, PointCloud, Pose,
    SceneEntity, SceneUpdate, SpherePrimitive,
};

/// `google.protobuf.Timestamp`
#[derive(Clone, Copy, PartialEq, Eq, prost::Message)]
pub struct Timestamp {
    #[prost(int64, tag = "1")]
    pub seconds: i64,
    #[prost(int32, tag = "2")]
    pub nanos: i32,
}

impl Timestamp {
    pub fn from_ns(t_ns: u64) -> Self {
        Self {
            seconds: (t_ns / 1_000_000_000) as i64,
            nanos: (t_ns % 1_000_000_000) as i32,
        }
    }

    /// Nanoseconds, or `None` for a negative or out-of-range time.
    pub fn to_ns(self) -> Option<u64> {
        let s = u64::try_from(self.seconds).ok()?;
        let n = u64::try_from(self.nanos)
            .ok()
            .filter(|&n| n < 1_000_000_000)?;
        s.checked_mul(1_000_000_000)?.checked_add(n)
    }
}

/// `foxglove.RawImage`
#[derive(Clone, PartialEq, Eq, prost::Message)]
pub struct RawImage {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "7")]
    pub frame_id: String,
    #[prost(fixed32, tag = "2")]
    pub width: u32,
    #[prost(fixed32, tag = "3")]
    pub height: u32,
    /// `mono8`, `rgb8`, `yuyv`, ...
    #[prost(string, tag = "4")]
    pub encoding: String,
    /// Bytes per row.
    #[prost(fixed32, tag = "5")]
    pub step: u32,
    #[prost(bytes = "vec", tag = "6")]
    pub data: Vec<u8>,
}

/// `foxglove.CompressedImage`
#[derive(Clone, PartialEq, Eq, prost::Message)]
pub struct CompressedImage {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "4")]
    pub frame_id: String,
    #[prost(bytes = "vec", tag = "2")]
    pub data: Vec<u8>,
    /// `jpeg`, `png`, `webp`, `avif`
    #[prost(string, tag = "3")]
    pub format: String,
}

/// `foxglove.JointState`
#[derive(Clone, PartialEq, prost::Message)]
pub struct JointState {
    #[prost(string, tag = "1")]
    pub name: String,
    /// Radians for revolute joints.
    #[prost(double, optional, tag = "2")]
    pub position: Option<f64>,
    #[prost(double, optional, tag = "3")]
    pub velocity: Option<f64>,
    #[prost(double, optional, tag = "4")]
    pub acceleration: Option<f64>,
    #[prost(double, optional, tag = "5")]
    pub effort: Option<f64>,
}

/// `foxglove.JointStates`
#[derive(Clone, PartialEq, prost::Message)]
pub struct JointStates {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(message, repeated, tag = "2")]
    pub joints: Vec<JointState>,
}

impl JointStates {
    /// Angles `deg` of joints `names`, in radians as Foxglove expects.
    pub fn from_degrees(t_ns: u64, names: &[String], deg: &[f64]) -> Self {
        Self {
            timestamp: Some(Timestamp::from_ns(t_ns)),
            joints: names
                .iter()
                .zip(deg)
                .map(|(name, d)| JointState {
                    name: name.clone(),
                    position: Some(d.to_radians()),
                    ..Default::default()
                })
                .collect(),
        }
    }
}

/// `foxglove.CameraCalibration`: a pinhole camera's intrinsics.
#[derive(Clone, PartialEq, prost::Message)]
pub struct CameraCalibration {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "9")]
    pub frame_id: String,
    #[prost(fixed32, tag = "2")]
    pub width: u32,
    #[prost(fixed32, tag = "3")]
    pub height: u32,
    #[prost(string, tag = "4")]
    pub distortion_model: String,
    #[prost(double, repeated, tag = "5")]
    pub d: Vec<f64>,
    /// 3x3 row-major intrinsic matrix.
    #[prost(double, repeated, tag = "6")]
    pub k: Vec<f64>,
    /// 3x3 row-major rectification matrix.
    #[prost(double, repeated, tag = "7")]
    pub r: Vec<f64>,
    /// 3x4 row-major projection matrix.
    #[prost(double, repeated, tag = "8")]
    pub p: Vec<f64>,
}

/// `foxglove.Vector3`
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Vector3 {
    #[prost(double, tag = "1")]
    pub x: f64,
    #[prost(double, tag = "2")]
    pub y: f64,
    #[prost(double, tag = "3")]
    pub z: f64,
}

/// `foxglove.Quaternion`
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Quaternion {
    #[prost(double, tag = "1")]
    pub x: f64,
    #[prost(double, tag = "2")]
    pub y: f64,
    #[prost(double, tag = "3")]
    pub z: f64,
    #[prost(double, tag = "4")]
    pub w: f64,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FrameTransform {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub parent_frame_id: String,
    #[prost(string, tag = "3")]
    pub child_frame_id: String,
    #[prost(message, optional, tag = "4")]
    pub translation: Option<Vector3>,
    #[prost(message, optional, tag = "5")]
    pub rotation: Option<Quaternion>,
}

/// `foxglove.FrameTransforms`
#[derive(Clone, PartialEq, prost::Message)]
pub struct FrameTransforms {
    #[prost(message, repeated, tag = "1")]
    pub transforms: Vec<FrameTransform>,
}

/// A schema as an MCAP schema record holds it.
pub struct Schema {
    pub name: &'static str,
    pub encoding: &'static str,
    pub data: &'static [u8],
}

/// `NAME`: the schema `foxglove.MESSAGE`, its descriptor in `MESSAGE.bin`.
macro_rules! schemas {
    ($($name:ident = $message:literal;)+) => {
        $(pub const $name: Schema = Schema {
            name: concat!("foxglove.", $message),
            encoding: "protobuf",
            data: include_bytes!(concat!($message, ".bin")),
        };)+
    };
}

schemas! {
    RAW_IMAGE = "RawImage";
    COMPRESSED_IMAGE = "CompressedImage";
    JOINT_STATES = "JointStates";
    CAMERA_CALIBRATION = "CameraCalibration";
    FRAME_TRANSFORMS = "FrameTransforms";
    POINT_CLOUD = "PointCloud";
    SCENE_UPDATE = "SceneUpdate";
}

#[cfg(test)]
mod tests {
    use prost::Message;
    use prost_types::field_descriptor_proto::{Label, Type};
    use prost_types::{DescriptorProto, FileDescriptorSet};

    use super::*;

    fn message<'a>(set: &'a FileDescriptorSet, full_name: &str) -> &'a DescriptorProto {
        let (package, name) = full_name.rsplit_once('.').unwrap();
        set.file
            .iter()
            .filter(|f| f.package() == package)
            .flat_map(|f| &f.message_type)
            .find(|m| m.name() == name)
            .unwrap_or_else(|| panic!("{full_name} not in the descriptor set"))
    }

    /// (field name, number, type, repeated) of every field of `full_name`.
    fn fields(set: &FileDescriptorSet, full_name: &str) -> Vec<(String, i32, Type, bool)> {
        let mut f: Vec<_> = message(set, full_name)
            .field
            .iter()
            .map(|f| {
                (
                    f.name().to_string(),
                    f.number(),
                    f.r#type(),
                    f.label() == Label::Repeated,
                )
            })
            .collect();
        f.sort_by_key(|x| x.1);
        f
    }

    fn owned(v: &[(&str, i32, Type, bool)]) -> Vec<(String, i32, Type, bool)> {
        v.iter()
            .map(|(n, i, t, r)| (n.to_string(), *i, *t, *r))
            .collect()
    }

    #[test]
    fn structs_match_the_published_descriptors() {
        let raw = FileDescriptorSet::decode(RAW_IMAGE.data).unwrap();
        assert_eq!(
            fields(&raw, "foxglove.RawImage"),
            owned(&[
                ("timestamp", 1, Type::Message, false),
                ("width", 2, Type::Fixed32, false),
                ("height", 3, Type::Fixed32, false),
                ("encoding", 4, Type::String, false),
                ("step", 5, Type::Fixed32, false),
                ("data", 6, Type::Bytes, false),
                ("frame_id", 7, Type::String, false),
            ])
        );
        assert_eq!(
            fields(&raw, "google.protobuf.Timestamp"),
            owned(&[
                ("seconds", 1, Type::Int64, false),
                ("nanos", 2, Type::Int32, false),
            ])
        );
        let jpeg = FileDescriptorSet::decode(COMPRESSED_IMAGE.data).unwrap();
        assert_eq!(
            fields(&jpeg, "foxglove.CompressedImage"),
            owned(&[
                ("timestamp", 1, Type::Message, false),
                ("data", 2, Type::Bytes, false),
                ("format", 3, Type::String, false),
                ("frame_id", 4, Type::String, false),
            ])
        );
        let joints = FileDescriptorSet::decode(JOINT_STATES.data).unwrap();
        assert_eq!(
            fields(&joints, "foxglove.JointStates"),
            owned(&[
                ("timestamp", 1, Type::Message, false),
                ("joints", 2, Type::Message, true),
            ])
        );
        assert_eq!(
            fields(&joints, "foxglove.JointState"),
            owned(&[
                ("name", 1, Type::String, false),
                ("position", 2, Type::Double, false),
                ("velocity", 3, Type::Double, false),
                ("acceleration", 4, Type::Double, false),
                ("effort", 5, Type::Double, false),
            ])
        );
        let calib = FileDescriptorSet::decode(CAMERA_CALIBRATION.data).unwrap();
        assert_eq!(
            fields(&calib, "foxglove.CameraCalibration"),
            owned(&[
                ("timestamp", 1, Type::Message, false),
                ("width", 2, Type::Fixed32, false),
                ("height", 3, Type::Fixed32, false),
                ("distortion_model", 4, Type::String, false),
                ("D", 5, Type::Double, true),
                ("K", 6, Type::Double, true),
                ("R", 7, Type::Double, true),
                ("P", 8, Type::Double, true),
                ("frame_id", 9, Type::String, false),
            ])
        );
        let tf = FileDescriptorSet::decode(FRAME_TRANSFORMS.data).unwrap();
        assert_eq!(
            fields(&tf, "foxglove.FrameTransforms"),
            owned(&[("transforms", 1, Type::Message, true)])
        );
        assert_eq!(
            fields(&tf, "foxglove.FrameTransform"),
            owned(&[
                ("timestamp", 1, Type::Message, false),
                ("parent_frame_id", 2, Type::String, false),
                ("child_frame_id", 3, Type::String, false),
                ("translation", 4, Type::Message, false),
                ("rotation", 5, Type::Message, false),
            ])
        );
        let xyz = [
            ("x", 1, Type::Double, false),
            ("y", 2, Type::Double, false),
            ("z", 3, Type::Double, false),
        ];
        assert_eq!(fields(&tf, "foxglove.Vector3"), owned(&xyz));
        let mut xyzw = xyz.to_vec();
        xyzw.push(("w", 4, Type::Double, false));
        assert_eq!(fields(&tf, "foxglove.Quaternion"), owned(&xyzw));
    }

    /// Every field in `ours` is in `full_name` with its number and type
    /// (an enum is an int32 on the wire); fields we leave out are allowed.
    fn has_fields(set: &FileDescriptorSet, full_name: &str, ours: &[(&str, i32, Type, bool)]) {
        let published = fields(set, full_name);
        for &(name, number, ty, repeated) in ours {
            let found = published
                .iter()
                .find(|f| f.0 == name)
                .unwrap_or_else(|| panic!("{full_name}.{name} is not published"));
            let ty_found = if found.2 == Type::Enum {
                Type::Int32
            } else {
                found.2
            };
            assert_eq!(
                (found.1, ty_found, found.3),
                (number, ty, repeated),
                "{full_name}.{name}"
            );
        }
    }

    #[test]
    fn scene_structs_match_the_published_descriptors() {
        let pc = FileDescriptorSet::decode(POINT_CLOUD.data).unwrap();
        has_fields(
            &pc,
            "foxglove.PointCloud",
            &[
                ("timestamp", 1, Type::Message, false),
                ("frame_id", 2, Type::String, false),
                ("pose", 3, Type::Message, false),
                ("point_stride", 4, Type::Fixed32, false),
                ("fields", 5, Type::Message, true),
                ("data", 6, Type::Bytes, false),
            ],
        );
        has_fields(
            &pc,
            "foxglove.PackedElementField",
            &[
                ("name", 1, Type::String, false),
                ("offset", 2, Type::Fixed32, false),
                ("type", 3, Type::Int32, false),
            ],
        );
        has_fields(
            &pc,
            "foxglove.Pose",
            &[
                ("position", 1, Type::Message, false),
                ("orientation", 2, Type::Message, false),
            ],
        );
        let float32 = message(&pc, "foxglove.PackedElementField")
            .enum_type
            .iter()
            .flat_map(|e| &e.value)
            .find(|v| v.name() == "FLOAT32")
            .unwrap();
        assert_eq!(float32.number(), NUMERIC_FLOAT32);
        let scene = FileDescriptorSet::decode(SCENE_UPDATE.data).unwrap();
        has_fields(
            &scene,
            "foxglove.SceneUpdate",
            &[("entities", 2, Type::Message, true)],
        );
        has_fields(
            &scene,
            "foxglove.SceneEntity",
            &[
                ("timestamp", 1, Type::Message, false),
                ("frame_id", 2, Type::String, false),
                ("id", 3, Type::String, false),
                ("spheres", 9, Type::Message, true),
                ("lines", 11, Type::Message, true),
            ],
        );
        has_fields(
            &scene,
            "foxglove.LinePrimitive",
            &[
                ("type", 1, Type::Int32, false),
                ("pose", 2, Type::Message, false),
                ("thickness", 3, Type::Double, false),
                ("scale_invariant", 4, Type::Bool, false),
                ("points", 5, Type::Message, true),
                ("color", 6, Type::Message, false),
            ],
        );
        has_fields(
            &scene,
            "foxglove.SpherePrimitive",
            &[
                ("pose", 1, Type::Message, false),
                ("size", 2, Type::Message, false),
                ("color", 3, Type::Message, false),
            ],
        );
        let xyz = [
            ("x", 1, Type::Double, false),
            ("y", 2, Type::Double, false),
            ("z", 3, Type::Double, false),
        ];
        has_fields(&scene, "foxglove.Point3", &xyz);
        has_fields(
            &scene,
            "foxglove.Color",
            &[
                ("r", 1, Type::Double, false),
                ("g", 2, Type::Double, false),
                ("b", 3, Type::Double, false),
                ("a", 4, Type::Double, false),
            ],
        );
        let cloud = PointCloud::xyz(1, "world", [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(cloud.data.len(), 2 * cloud.point_stride as usize);
        assert_eq!(
            f32::from_le_bytes(cloud.data[16..20].try_into().unwrap()),
            5.0
        );
    }

    #[test]
    fn messages_round_trip_and_garbage_is_an_error() {
        let img = RawImage {
            timestamp: Some(Timestamp::from_ns(12_345_678_901)),
            frame_id: "cam0".into(),
            width: 2,
            height: 1,
            encoding: "mono8".into(),
            step: 2,
            data: vec![7, 9],
        };
        let bytes = img.encode_to_vec();
        assert_eq!(RawImage::decode(bytes.as_slice()).unwrap(), img);
        assert_eq!(img.timestamp.unwrap().to_ns(), Some(12_345_678_901));
        assert!(RawImage::decode(&bytes[..bytes.len() - 1]).is_err());
        assert_eq!(
            Timestamp {
                seconds: -1,
                nanos: 0
            }
            .to_ns(),
            None
        );
    }
}
