//! The daemon's IPC thread against a real client over iceoryx2 shared
//! memory: malformed goals are rejected by the thread itself, valid ones
//! reach the control plane, responses stream back, halts are answered, and
//! a client that disappears is reported instead of stalling anything.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use visroad::daemon::health::Health;
use visroad::daemon::ipc_server::{self, FromIpc, IpcSettings, ToIpc};
use visroad_ipc::*;

struct Harness {
    prefix: String,
    to_ipc: SyncSender<ToIpc>,
    from_ipc: Receiver<FromIpc>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for Harness {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().unwrap();
        }
    }
}

fn start(tag: &str) -> Harness {
    let prefix = crate::common::sim_daemon::unique_prefix("vrd", tag);
    let (to_control, from_ipc) = sync_channel(8);
    let (to_ipc, from_control) = sync_channel(64);
    let (ready_tx, ready_rx) = sync_channel(1);
    let stop = Arc::new(AtomicBool::new(false));
    let settings = IpcSettings {
        prefix: prefix.clone(),
        limits: GoalLimits {
            n_joints: 3,
            width: 4,
            height: 2,
            max_compressed_len: 64,
        },
    };
    let hb = Health::new().register("ipc");
    let s = stop.clone();
    let thread = std::thread::spawn(move || {
        ipc_server::run(settings, to_control, from_control, s, hb, ready_tx)
    });
    ready_rx
        .recv_timeout(Duration::from_secs(5))
        .unwrap()
        .unwrap();
    Harness {
        prefix,
        to_ipc,
        from_ipc,
        stop,
        thread: Some(thread),
    }
}

fn client_node(prefix: &str) -> Node<ipc::Service> {
    NodeBuilder::new()
        .config(&node_config(prefix).unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn wait<T>(mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out");
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn joint_goal(id: u64, q: [f64; 3]) -> GoalRequestHeader {
    let mut h = GoalRequestHeader {
        protocol_version: PROTOCOL_VERSION,
        kind: GoalKind::Joints as u32,
        request_id: id,
        n_joints: 3,
        ..Default::default()
    };
    h.goal_deg[..3].copy_from_slice(&q);
    h
}

#[test]
fn goals_are_validated_forwarded_and_answered() {
    let h = start("goal");
    let node = client_node(&h.prefix);
    let services = Services::open(&node).unwrap();
    let client = services
        .goal
        .client_builder()
        .initial_max_slice_len(16)
        .create()
        .unwrap();

    // A header that lies about its payload is rejected by the IPC thread.
    let mut bad = client.loan_slice_uninit(3).unwrap();
    *bad.user_header_mut() = joint_goal(1, [0.0; 3]);
    let pending_bad = bad.write_from_slice(&[1, 2, 3]).send().unwrap();
    let r = wait(|| pending_bad.receive().unwrap().map(|r| *r));
    assert_eq!(GoalEvent::try_from(r.event), Ok(GoalEvent::Rejected));
    assert_eq!(
        RejectReason::try_from(r.reason),
        Ok(RejectReason::BadRequest)
    );
    assert_eq!(r.request_id, 1);
    assert!(
        h.from_ipc.try_recv().is_err(),
        "a bad request never reaches the control plane"
    );

    // A valid goal reaches the control plane; its responses stream back.
    let mut ok = client.loan_slice_uninit(0).unwrap();
    *ok.user_header_mut() = joint_goal(2, [10.0, 20.0, -30.0]);
    let pending = ok.write_from_slice(&[]).send().unwrap();
    let goal = match h.from_ipc.recv_timeout(Duration::from_secs(5)).unwrap() {
        FromIpc::Goal(g) => g,
        other => panic!("{other:?}"),
    };
    assert_eq!(goal.header.request_id, 2);
    assert_eq!(&goal.header.goal_deg[..3], &[10.0, 20.0, -30.0]);
    for (event, last) in [(GoalEvent::Accepted, false), (GoalEvent::Done, true)] {
        let response = GoalResponse {
            request_id: 2,
            event: event as u32,
            ..Default::default()
        };
        h.to_ipc
            .send(ToIpc::Goal {
                ticket: goal.ticket,
                response: Box::new(response),
                last,
            })
            .unwrap();
    }
    let first = wait(|| pending.receive().unwrap().map(|r| *r));
    let second = wait(|| pending.receive().unwrap().map(|r| *r));
    assert_eq!(GoalEvent::try_from(first.event), Ok(GoalEvent::Accepted));
    assert_eq!(GoalEvent::try_from(second.event), Ok(GoalEvent::Done));
}

#[test]
fn halts_are_answered_and_vanished_clients_reported() {
    let h = start("halt");
    let node = client_node(&h.prefix);
    let services = Services::open(&node).unwrap();
    let halt = services.halt.client_builder().create().unwrap();
    let pending = halt
        .send_copy(HaltRequest {
            protocol_version: PROTOCOL_VERSION,
            request_id: 9,
            ..Default::default()
        })
        .unwrap();
    let ticket = match h.from_ipc.recv_timeout(Duration::from_secs(5)).unwrap() {
        FromIpc::Halt {
            ticket,
            request_id: 9,
        } => ticket,
        other => panic!("{other:?}"),
    };
    h.to_ipc
        .send(ToIpc::Halt {
            ticket,
            response: HaltResponse {
                request_id: 9,
                halted: 1,
                aborted_goal: 0,
            },
        })
        .unwrap();
    let r = wait(|| pending.receive().unwrap().map(|r| *r));
    assert_eq!((r.request_id, r.halted), (9, 1));

    // A goal whose client goes away is reported, and later responses to it are dropped.
    let client = services
        .goal
        .client_builder()
        .initial_max_slice_len(1)
        .create()
        .unwrap();
    let mut req = client.loan_slice_uninit(0).unwrap();
    *req.user_header_mut() = joint_goal(3, [0.0; 3]);
    let pending = req.write_from_slice(&[]).send().unwrap();
    let ticket = match h.from_ipc.recv_timeout(Duration::from_secs(5)).unwrap() {
        FromIpc::Goal(g) => g.ticket,
        other => panic!("{other:?}"),
    };
    drop(pending);
    let gone = wait(|| match h.from_ipc.try_recv() {
        Ok(FromIpc::ClientGone(t)) => Some(t),
        _ => None,
    });
    assert_eq!(gone, ticket);
    let response = GoalResponse {
        request_id: 3,
        event: GoalEvent::Done as u32,
        ..Default::default()
    };
    h.to_ipc
        .send(ToIpc::Goal {
            ticket,
            response: Box::new(response),
            last: true,
        })
        .unwrap();
}
