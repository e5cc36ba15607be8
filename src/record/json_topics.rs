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

/// `/goal`: every response the daemon gives a goal (accepted, progress,
/// done, rejected, aborted).
pub const GOAL: JsonTopic = JsonTopic {
    topic: "/goal",
    schema_name: "visroad.GoalResponse",
    schema: r#"{"type":"object","title":"visroad.GoalResponse","properties":{"request_id":{"type":"integer"},"event":{"type":"string","enum":["Accepted","Rejected","Progress","Done","Aborted"]},"reason":{"type":["string","null"],"description":"why a goal was rejected or aborted"},"detail":{"type":["string","null"],"description":"the reason in words"},"plan_id":{"type":"integer"},"waypoints_total":{"type":"integer"},"waypoints_reached":{"type":"integer"},"goal_deg":{"type":"array","items":{"type":"number"},"description":"the goal as understood (estimated for image goals), learned joints"},"goal_sigma_deg":{"type":"array","items":{"type":"number"}},"position_deg":{"type":"array","items":{"type":"number"},"description":"the controller's reading when the response was sent, learned joints"}},"required":["request_id","event","plan_id","waypoints_total","waypoints_reached","goal_deg","goal_sigma_deg","position_deg"]}"#,
};

/// `/plan`: the waypoints of each plan as it goes to the controller.
pub const PLAN: JsonTopic = JsonTopic {
    topic: "/plan",
    schema_name: "visroad.Plan",
    schema: r#"{"type":"object","title":"visroad.Plan","properties":{"plan_id":{"type":"integer"},"waypoints_deg":{"type":"array","items":{"type":"array","items":{"type":"number"}},"description":"every axis of each waypoint, degrees, in order"}},"required":["plan_id","waypoints_deg"]}"#,
};

/// `/status`: the daemon's state whenever it changes.
pub const STATUS: JsonTopic = JsonTopic {
    topic: "/status",
    schema_name: "visroad.Status",
    schema: r#"{"type":"object","title":"visroad.Status","properties":{"mode":{"type":"string","enum":["Live","Sim","DryRun"]},"arm":{"type":"string","enum":["Disconnected","Idle","Moving","Halted","Fault"]},"cameras":{"type":"string","enum":["Starting","Streaming","Lost"]},"last_error":{"type":["string","null"]},"views":{"type":"array","items":{"type":["string","null"]},"description":"per camera: null while its view is healthy, else why it is disturbed"}},"required":["mode","arm","cameras","views"]}"#,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_schemas_titled_by_their_names() {
        for t in [ESTIMATE, SERIAL, GOAL, PLAN, STATUS] {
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
