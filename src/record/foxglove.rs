//! The Foxglove message schemas recordings use, protobuf-encoded so that
//! Foxglove opens the files as they are: `foxglove.RawImage`,
//! `foxglove.CompressedImage` and `foxglove.JointStates`.
//!
//! The schema data of each channel is the published `FileDescriptorSet`,
//! copied unchanged from the `foxglove` crate 0.30.3 (MIT licence,
//! `src/messages/data/`) into `foxglove/`. The message structs are written
//! here against the same field numbers and types; a test checks them
//! against the descriptors, so the two cannot drift apart.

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

/// A schema as an MCAP schema record holds it.
pub struct Schema {
    pub name: &'static str,
    pub encoding: &'static str,
    pub data: &'static [u8],
}

pub const RAW_IMAGE: Schema = Schema {
    name: "foxglove.RawImage",
    encoding: "protobuf",
    data: include_bytes!("foxglove/RawImage.bin"),
};

pub const COMPRESSED_IMAGE: Schema = Schema {
    name: "foxglove.CompressedImage",
    encoding: "protobuf",
    data: include_bytes!("foxglove/CompressedImage.bin"),
};

pub const JOINT_STATES: Schema = Schema {
    name: "foxglove.JointStates",
    encoding: "protobuf",
    data: include_bytes!("foxglove/JointStates.bin"),
};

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
