//! The daemon's ROS 2 bridge (`[ros2]`, `daemon --ros2`): a DDS node of its
//! own thread. It publishes the controller's latest reading on
//! `joint_states` at `ros2.joint_states_hz` (as a ros2_control
//! joint_state_broadcaster does: the serial link reads the arm only a few
//! times a second while it stands) and every estimate on `estimate`
//! (`sensor_msgs/JointState`, radians, stamped on the wall clock with the
//! reading's or the frames' time), every goal response of any client on `goal_status`
//! (`std_msgs/String`: the JSON `daemon --record` writes on `/goal`), and
//! takes `trajectory_msgs/JointTrajectory` on `goal`: its last point is a
//! joint goal, sent to the daemon over IPC like any other client's, so it
//! meets every check a goal meets; a trajectory without points is a halt,
//! as a ros2_control trajectory controller takes it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use serde_json::json;
use visroad_camera::clock::wall_minus_monotonic_ns;
use visroad_ros2::{Header, JointState, JointTrajectory, Ros2Node, Ros2Options, Time};

use super::client::{GoalStream, IpcClient, fresh_request_id, joint_goal};
use super::session::{self, Event};
use crate::config::Config;

/// Events queued for the bridge; a full queue drops the newest.
const QUEUE: usize = 64;
/// How often the thread looks for goals when nothing is published.
const POLL: Duration = Duration::from_millis(10);
/// How long a halt from ROS 2 waits for the daemon's answer.
const HALT_WAIT: Duration = Duration::from_secs(5);

/// The events the bridge publishes, from any thread, never blocking.
#[derive(Debug, Clone)]
pub struct Ros2Feed {
    tx: SyncSender<Event>,
}

impl Ros2Feed {
    /// Queues what the bridge publishes (readings, estimates, goal responses).
    pub fn send(&self, event: &Event) {
        if matches!(
            event,
            Event::Estimate(_) | Event::Joints(_) | Event::Goal { .. }
        ) {
            let _ = self.tx.try_send(event.clone());
        }
    }
}

/// The bridge's thread; stopped and joined on drop.
pub struct Ros2Bridge {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Ros2Bridge {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Names and units of what goes out, from the configuration.
struct Joints {
    /// Every axis, for the controller's readings.
    all: Vec<String>,
    /// The learned joints (`arm.learned`), for estimates and goals.
    learned: Vec<String>,
}

impl Joints {
    fn of(cfg: &Config) -> Self {
        let all: Vec<String> = cfg.arm.joints.iter().map(|j| j.name.clone()).collect();
        let learned = cfg.arm.learned.iter().map(|&i| all[i].clone()).collect();
        Self { all, learned }
    }
}

impl Ros2Bridge {
    /// Joins the DDS domain of `cfg.ros2` on a thread of its own and
    /// returns once the node's topics exist; goals go to the daemon of
    /// `cfg.daemon.ipc_prefix`, whose IPC services must be up.
    pub fn start(cfg: &Config) -> anyhow::Result<(Self, Ros2Feed)> {
        let options = Ros2Options {
            domain_id: cfg.ros2.domain_id,
            namespace: cfg.ros2.namespace.clone(),
            node_name: "visroad".into(),
        };
        let joints = Joints::of(cfg);
        let period = crate::config::seconds::POLL_RATE
            .period(cfg.ros2.joint_states_hz)
            .map_err(|m| anyhow::anyhow!("ros2.joint_states_hz {m}"))?;
        let prefix = cfg.daemon.ipc_prefix.clone();
        let (tx, rx) = sync_channel(QUEUE);
        let (ready_tx, ready_rx) = sync_channel(1);
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::Builder::new()
            .name("ros2".into())
            .spawn(move || {
                let setup = Ros2Node::new(&options)
                    .map_err(anyhow::Error::from)
                    .and_then(|node| Ok((node, IpcClient::connect(&prefix)?)));
                match setup {
                    Ok((node, client)) => {
                        tracing::info!(
                            domain = options.domain_id,
                            topics = ?node.topics(),
                            "ROS 2 bridge up"
                        );
                        let _ = ready_tx.send(Ok(()));
                        run(&node, &client, &joints, period, &rx, &s);
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .context("starting the ros2 thread")?;
        let bridge = Self {
            stop,
            thread: Some(thread),
        };
        ready_rx
            .recv_timeout(Duration::from_secs(30))
            .context("the ROS 2 bridge did not start within 30 s")??;
        Ok((bridge, Ros2Feed { tx }))
    }
}

fn run(
    node: &Ros2Node,
    client: &IpcClient,
    joints: &Joints,
    period: Duration,
    events: &Receiver<Event>,
    stop: &AtomicBool,
) {
    let offset = wall_minus_monotonic_ns();
    let stamp = |t_ns: u64| Time::from_unix_ns(t_ns.saturating_add_signed(offset));
    // The goal last sent; its responses reach us as events, the stream only
    // keeps the request alive.
    let mut last: Option<GoalStream> = None;
    let mut reading = None;
    let mut next_states = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        let wait = next_states
            .saturating_duration_since(Instant::now())
            .min(POLL);
        let published = match events.recv_timeout(wait) {
            Ok(Event::Joints(r)) => {
                reading = Some(joint_state(stamp(r.t_ns), &joints.all, &r.joints_deg));
                Ok(())
            }
            Ok(Event::Estimate(e)) => {
                node.publish_estimate(joint_state(stamp(e.t_ns()), &joints.learned, &e.mean))
            }
            Ok(Event::Goal { response, .. }) => {
                node.publish_goal_status(session::goal(&response).to_string())
            }
            Ok(_) | Err(RecvTimeoutError::Timeout) => Ok(()),
            Err(RecvTimeoutError::Disconnected) => return,
        };
        let states = match &reading {
            Some(r) if Instant::now() >= next_states => {
                // Late (a stalled thread), the beat starts again from now
                // rather than catching up in a burst.
                let now = Instant::now();
                next_states = (next_states + period).max(now + period / 2);
                node.publish_joint_states(r.clone())
            }
            _ => Ok(()),
        };
        if let Err(e) = published.and(states) {
            tracing::warn!(error = %e, "ROS 2 publish failed");
        }
        loop {
            match node.take_goal() {
                Ok(Some(goal)) => take(node, client, joints, &goal, &mut last),
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!(error = %e, "ROS 2 goal unreadable");
                    break;
                }
            }
        }
    }
}

fn joint_state(stamp: Time, names: &[String], deg: &[f64]) -> JointState {
    JointState {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        name: names.to_vec(),
        position: deg.iter().map(|d| d.to_radians()).collect(),
        velocity: Vec::new(),
        effort: Vec::new(),
    }
}

/// A goal from ROS 2: sent to the daemon, or refused on `goal_status`.
fn take(
    node: &Ros2Node,
    client: &IpcClient,
    joints: &Joints,
    goal: &JointTrajectory,
    last: &mut Option<GoalStream>,
) {
    let id = fresh_request_id();
    let outcome = if goal.points.is_empty() {
        halt(client, id)
    } else {
        match goal_degrees(goal, &joints.learned) {
            Ok(q) => match client.send_goal(joint_goal(id, &q), &[]) {
                Ok(Some(stream)) => {
                    tracing::info!(request_id = id, goal_deg = ?q, "ROS 2 goal sent");
                    *last = Some(stream);
                    return;
                }
                Ok(None) => Err("no daemon serves goals".to_string()),
                Err(e) => Err(e.to_string()),
            },
            Err(detail) => Err(detail),
        }
    };
    let doc = match outcome {
        Ok(doc) => doc,
        Err(detail) => {
            tracing::warn!(request_id = id, detail, "ROS 2 goal refused");
            json!({ "request_id": id, "event": "Rejected", "reason": "BadRequest", "detail": detail })
        }
    };
    if let Err(e) = node.publish_goal_status(doc.to_string()) {
        tracing::warn!(error = %e, "ROS 2 publish failed");
    }
}

fn halt(client: &IpcClient, id: u64) -> Result<serde_json::Value, String> {
    match client.halt(id, HALT_WAIT) {
        Ok(Some(r)) => Ok(json!({
            "request_id": id,
            "event": "Halt",
            "halted": r.halted != 0,
            "aborted_goal": r.aborted_goal != 0,
        })),
        Ok(None) => Err(format!(
            "the daemon did not answer the halt within {HALT_WAIT:?}"
        )),
        Err(e) => Err(e.to_string()),
    }
}

/// The trajectory's last point as the learned joints in degrees, each named
/// once; the error says what was expected.
fn goal_degrees(goal: &JointTrajectory, learned: &[String]) -> Result<Vec<f64>, String> {
    let point = goal.points.last().expect("a point");
    if point.positions.len() != goal.joint_names.len() {
        return Err(format!(
            "the last point has {} positions for {} joint names",
            point.positions.len(),
            goal.joint_names.len()
        ));
    }
    learned
        .iter()
        .map(|name| {
            let mut at = goal
                .joint_names
                .iter()
                .enumerate()
                .filter(|(_, n)| *n == name);
            match (at.next(), at.next()) {
                (Some((i, _)), None) if point.positions[i].is_finite() => {
                    Ok(point.positions[i].to_degrees())
                }
                (Some(_), None) => Err(format!("joint `{name}` is not a finite angle")),
                _ => Err(format!(
                    "expected each of the learned joints {learned:?} named once (radians), \
                     got {:?}",
                    goal.joint_names
                )),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use visroad_ros2::JointTrajectoryPoint;

    use super::*;

    fn trajectory(names: &[&str], positions: &[f64]) -> JointTrajectory {
        JointTrajectory {
            header: Header::default(),
            joint_names: names.iter().map(|n| n.to_string()).collect(),
            points: vec![JointTrajectoryPoint {
                positions: positions.to_vec(),
                ..Default::default()
            }],
        }
    }

    #[test]
    fn a_goal_is_its_last_point_in_the_learned_order_in_degrees() {
        let learned: Vec<String> = ["waist", "shoulder", "elbow"].map(String::from).to_vec();
        let pi = std::f64::consts::PI;
        // Any order, extra joints ignored.
        let t = trajectory(
            &["elbow", "wrist", "waist", "shoulder"],
            &[pi / 2.0, 1.0, 0.0, -pi],
        );
        let q = goal_degrees(&t, &learned).unwrap();
        assert!((q[0] - 0.0).abs() < 1e-9 && (q[1] + 180.0).abs() < 1e-9);
        assert!((q[2] - 90.0).abs() < 1e-9);
        // Missing, twice, not finite, lengths that disagree.
        for (names, pos) in [
            (&["waist", "shoulder"][..], &[0.0, 0.0][..]),
            (
                &["waist", "waist", "shoulder", "elbow"],
                &[0.0, 0.0, 0.0, 0.0],
            ),
        ] {
            let e = goal_degrees(&trajectory(names, pos), &learned).unwrap_err();
            assert!(e.contains("named once") && e.contains("shoulder"), "{e}");
        }
        let e = goal_degrees(
            &trajectory(&["waist", "shoulder", "elbow"], &[0.0, f64::NAN, 0.0]),
            &learned,
        )
        .unwrap_err();
        assert!(e.contains("`shoulder` is not a finite angle"), "{e}");
        let e = goal_degrees(
            &trajectory(&["waist", "shoulder", "elbow"], &[0.0]),
            &learned,
        )
        .unwrap_err();
        assert!(e.contains("1 positions for 3 joint names"), "{e}");
    }

    #[test]
    fn a_joint_state_is_in_radians_with_its_names() {
        let names = vec!["a".to_string(), "b".to_string()];
        let js = joint_state(Time::from_unix_ns(5), &names, &[180.0, -90.0]);
        assert_eq!(js.name, names);
        assert!((js.position[0] - std::f64::consts::PI).abs() < 1e-12);
        assert!((js.position[1] + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(js.header.stamp.nanosec, 5);
    }
}
