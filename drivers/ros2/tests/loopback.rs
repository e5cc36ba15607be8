//! The node and a client node, two DDS participants in one process, on a
//! loopback of their own: what one publishes the other receives, field for
//! field.

#[path = "support/netns.rs"]
mod netns;

use std::time::{Duration, Instant};

use visroad_ros2::{
    Header, JointState, JointTrajectory, JointTrajectoryPoint, Ros2Client, Ros2Node, Ros2Options,
    Time,
};

fn options(name: &str) -> Ros2Options {
    Ros2Options {
        domain_id: 7,
        namespace: "/vrtest".into(),
        node_name: name.into(),
    }
}

/// Calls `send` until `recv` gives something (discovery takes a while).
fn until<T>(mut send: impl FnMut(), mut recv: impl FnMut() -> Option<T>) -> T {
    let end = Instant::now() + Duration::from_secs(20);
    loop {
        send();
        let stop = Instant::now() + Duration::from_millis(100);
        while Instant::now() < stop {
            if let Some(v) = recv() {
                return v;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(Instant::now() < end, "nothing arrived within 20 s");
    }
}

#[test]
fn what_the_node_publishes_the_client_receives_and_back() {
    if !netns::inside() {
        netns::run_inside("what_the_node_publishes_the_client_receives_and_back", &[]);
        return;
    }
    let node = Ros2Node::new(&options("visroad")).unwrap();
    let client = Ros2Client::new(&options("client")).unwrap();
    assert_eq!(node.topics(), client.topics());
    assert_eq!(node.topics().joint_states, "/vrtest/joint_states");

    let js = JointState {
        header: Header {
            stamp: Time::from_unix_ns(1_766_000_000_500_000_000),
            frame_id: "base".into(),
        },
        name: vec!["waist".into(), "shoulder".into()],
        position: vec![0.25, -1.5],
        velocity: vec![],
        effort: vec![],
    };
    let got = until(
        || node.publish_joint_states(js.clone()).unwrap(),
        || client.take_joint_states().unwrap(),
    );
    assert_eq!(got, js);
    let est = JointState {
        position: vec![0.5, 0.75],
        ..js.clone()
    };
    let got = until(
        || node.publish_estimate(est.clone()).unwrap(),
        || client.take_estimate().unwrap(),
    );
    assert_eq!(got, est);

    let goal = JointTrajectory {
        header: Header::default(),
        joint_names: vec!["waist".into(), "shoulder".into(), "elbow".into()],
        points: vec![JointTrajectoryPoint {
            positions: vec![0.1, 0.2, 0.3],
            ..Default::default()
        }],
    };
    let got = until(
        || client.publish_goal(goal.clone()).unwrap(),
        || node.take_goal().unwrap(),
    );
    assert_eq!(got, goal);
    let got = until(
        || {
            node.publish_goal_status("{\"event\":\"Done\"}".into())
                .unwrap()
        },
        || client.take_goal_status().unwrap(),
    );
    assert_eq!(got, "{\"event\":\"Done\"}");
}

#[test]
fn a_namespace_that_is_not_absolute_is_refused_naming_it() {
    let mut o = options("visroad");
    o.namespace = "visroad".into();
    let e = Ros2Node::new(&o).err().unwrap().to_string();
    assert!(e.contains("`visroad`") && e.contains("/visroad"), "{e}");
}
