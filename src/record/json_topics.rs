//! The JSON topics of a `daemon --record` session, each with the JSON
//! Schema its channel carries, so Foxglove and other MCAP readers know the
//! fields without reading visroad's source.

/// A JSON topic and its schema.
#[derive(Debug, Clone, Copy)]
pub struct JsonTopic {
    pub topic: &'static str,
    /// The schema's name (its `title`).
    pub schema_name: &'static str,
    /// The JSON Schema, as text.
    pub schema: &'static str,
}

/// `/estimate`: one joint-angle estimate per frame pair.
pub const ESTIMATE: JsonTopic = JsonTopic {
    topic: "/estimate",
    schema_name: "visroad.Estimate",
    schema: r#"{"type":"object","title":"visroad.Estimate","properties":{"seq":{"type":"integer","description":"estimates since the daemon started"},"angles_deg":{"type":"array","items":{"type":"number"},"description":"learned joints, degrees (arm.learned order)"},"sigma_deg":{"type":"array","items":{"type":"number"},"description":"predictive standard deviation per joint, degrees"},"t_cam_ns":{"type":"array","items":{"type":"integer"},"description":"capture times of the pair's frames, CLOCK_MONOTONIC nanoseconds"},"latency_ns":{"type":"integer","description":"from the later capture to the estimate"}},"required":["seq","angles_deg","sigma_deg","t_cam_ns","latency_ns"]}"#,
};

/// `/serial`: the bytes on the controller's line, as they went.
pub const SERIAL: JsonTopic = JsonTopic {
    topic: "/serial",
    schema_name: "visroad.SerialTraffic",
    schema: r#"{"type":"object","title":"visroad.SerialTraffic","properties":{"dir":{"type":"string","enum":["tx","rx"],"description":"tx: sent to the controller; rx: received from it"},"text":{"type":"string","description":"the bytes (invalid UTF-8 replaced)"}},"required":["dir","text"]}"#,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_schemas_titled_by_their_names() {
        for t in [ESTIMATE, SERIAL] {
            let v: serde_json::Value = serde_json::from_str(t.schema).unwrap();
            assert_eq!(v["title"], t.schema_name, "{}", t.topic);
            assert_eq!(v["type"], "object");
            for key in v["required"].as_array().unwrap() {
                assert!(
                    v["properties"].get(key.as_str().unwrap()).is_some(),
                    "{}: {key}",
                    t.topic
                );
            }
        }
    }
}
