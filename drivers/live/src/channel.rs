//! What a channel is advertised as: topic, message encoding and schema.

use base64::Engine as _;

/// A channel's index in the server's list, which is also its advertised id.
pub type ChannelId = u32;

/// A schema as the protocol carries it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SchemaData {
    /// Binary schema data (a protobuf `FileDescriptorSet`): sent base64-encoded.
    Binary(&'static [u8]),
    /// Schema text (a JSON Schema): sent as it is.
    Text(&'static str),
}

/// One channel the server offers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: String,
    /// Message encoding: `protobuf`, `json`, ...
    pub encoding: &'static str,
    pub schema_name: &'static str,
    pub schema: SchemaData,
    /// The schema's encoding where the message encoding does not say it
    /// (`jsonschema` for JSON messages).
    pub schema_encoding: Option<&'static str>,
    /// Keep the last message and give it to every new subscriber.
    pub latched: bool,
}

impl ChannelSpec {
    /// A protobuf channel with the `FileDescriptorSet` `descriptor`.
    pub fn protobuf(topic: &str, schema_name: &'static str, descriptor: &'static [u8]) -> Self {
        Self {
            topic: topic.to_string(),
            encoding: "protobuf",
            schema_name,
            schema: SchemaData::Binary(descriptor),
            schema_encoding: None,
            latched: false,
        }
    }

    /// A JSON channel described by the JSON Schema `schema`.
    pub fn json(topic: &str, schema_name: &'static str, schema: &'static str) -> Self {
        Self {
            topic: topic.to_string(),
            encoding: "json",
            schema_name,
            schema: SchemaData::Text(schema),
            schema_encoding: Some("jsonschema"),
            latched: false,
        }
    }

    /// The same channel, latched.
    pub fn latched(self) -> Self {
        Self {
            latched: true,
            ..self
        }
    }

    /// The `advertise` entry of this channel as channel `id`.
    pub(crate) fn advertisement(&self, id: ChannelId) -> serde_json::Value {
        let schema = match &self.schema {
            SchemaData::Binary(b) => base64::engine::general_purpose::STANDARD.encode(b),
            SchemaData::Text(t) => t.to_string(),
        };
        let mut v = serde_json::json!({
            "id": id,
            "topic": self.topic,
            "encoding": self.encoding,
            "schemaName": self.schema_name,
            "schema": schema,
        });
        if let Some(e) = self.schema_encoding {
            v["schemaEncoding"] = e.into();
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_schemas_are_advertised_in_base64_and_json_ones_with_their_encoding() {
        let p = ChannelSpec::protobuf("/a", "pkg.A", &[0, 1, 2, 250]).advertisement(3);
        assert_eq!(p["id"], 3);
        assert_eq!(p["schema"], "AAEC+g==");
        assert!(p.get("schemaEncoding").is_none());
        let j = ChannelSpec::json("/b", "pkg.B", "{}")
            .latched()
            .advertisement(4);
        assert_eq!(j["schema"], "{}");
        assert_eq!(j["schemaEncoding"], "jsonschema");
        assert_eq!(j["encoding"], "json");
    }
}
