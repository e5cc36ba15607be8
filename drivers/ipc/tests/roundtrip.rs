//! Round trips over real iceoryx2 shared memory (`ipc::Service`), each test
//! in its own prefix so parallel tests never see each other.

use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use visroad_ipc::*;

fn node(prefix: &str) -> Node<ipc::Service> {
    NodeBuilder::new()
        .config(&node_config(prefix).unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn unique(tag: &str) -> String {
    format!("vrt_{tag}_{}_", std::process::id())
}

#[test]
fn image_goal_request_and_streamed_responses() {
    let prefix = unique("goal");
    let server_node = node(&prefix);
    let server_services = Services::open(&server_node).unwrap();
    let server = server_services.goal.server_builder().create().unwrap();

    let client_node = node(&prefix);
    let client_services = Services::open(&client_node).unwrap();
    let client = client_services
        .goal
        .client_builder()
        .initial_max_slice_len(64)
        .create()
        .unwrap();

    let header = GoalRequestHeader {
        protocol_version: PROTOCOL_VERSION,
        kind: GoalKind::Images as u32,
        request_id: 42,
        images: [
            ImageDesc {
                width: 4,
                height: 2,
                pixel_format: PixelCode::Gray8 as u32,
                byte_len: 8,
            },
            ImageDesc {
                width: 4,
                height: 2,
                pixel_format: PixelCode::Gray8 as u32,
                byte_len: 8,
            },
        ],
        ..Default::default()
    };
    let bytes: Vec<u8> = (0..16).collect();
    let mut req = client.loan_slice_uninit(bytes.len()).unwrap();
    *req.user_header_mut() = header;
    let pending = req.write_from_slice(&bytes).send().unwrap();

    let deadline = Instant::now() + Duration::from_secs(5);
    let active = loop {
        if let Some(a) = server.receive().unwrap() {
            break a;
        }
        assert!(Instant::now() < deadline, "request never arrived");
        std::thread::sleep(Duration::from_millis(1));
    };
    let limits = GoalLimits {
        n_joints: 3,
        width: 4,
        height: 2,
        max_compressed_len: 100,
    };
    let goal = validate_goal(active.user_header(), active.payload(), &limits).unwrap();
    assert!(matches!(goal, ValidGoal::Images { cam1, .. } if cam1 == &bytes[8..]));
    for event in [GoalEvent::Accepted, GoalEvent::Progress, GoalEvent::Done] {
        let r = GoalResponse {
            request_id: active.user_header().request_id,
            event: event as u32,
            ..Default::default()
        };
        active.send_copy(r).unwrap();
    }

    let mut seen = Vec::new();
    while seen.len() < 3 {
        if let Some(r) = pending.receive().unwrap() {
            assert_eq!(r.request_id, 42);
            seen.push(GoalEvent::try_from(r.event).unwrap());
        }
        assert!(
            Instant::now() < deadline,
            "responses never arrived: {seen:?}"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(
        seen,
        vec![GoalEvent::Accepted, GoalEvent::Progress, GoalEvent::Done]
    );
}

#[test]
fn late_subscriber_sees_the_last_status() {
    let prefix = unique("status");
    let daemon = node(&prefix);
    let services = Services::open(&daemon).unwrap();
    let publisher = services.status.publisher_builder().create().unwrap();
    let mut status = StatusMsg {
        mode: Mode::Sim as u32,
        arm_state: ArmState::Idle as u32,
        ..Default::default()
    };
    status.set_last_error("none yet");
    publisher.send_copy(status).unwrap();

    let client = node(&prefix);
    let subscriber = Services::open(&client)
        .unwrap()
        .status
        .subscriber_builder()
        .create()
        .unwrap();
    publisher.update_connections().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(s) = subscriber.receive().unwrap() {
            assert_eq!(Mode::try_from(s.mode), Ok(Mode::Sim));
            assert_eq!(s.last_error(), Some("none yet"));
            break;
        }
        assert!(Instant::now() < deadline, "history sample never arrived");
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn other_prefixes_are_isolated() {
    let a = node(&unique("iso_a"));
    let b = node(&unique("iso_b"));
    let pa = Services::open(&a)
        .unwrap()
        .estimate
        .publisher_builder()
        .create()
        .unwrap();
    let sb = Services::open(&b)
        .unwrap()
        .estimate
        .subscriber_builder()
        .create()
        .unwrap();
    pa.send_copy(EstimateMsg {
        seq: 1,
        ..Default::default()
    })
    .unwrap();
    std::thread::sleep(Duration::from_millis(20));
    assert!(sb.receive().unwrap().is_none());
}
