//! A ROS 2 client of the daemon without a ROS installation: joins DOMAIN,
//! prints the rate of `NAMESPACE/estimate` and `NAMESPACE/joint_states`
//! over SECONDS with the last of each, and, given JOINT=RADIANS pairs,
//! first sends them as a goal and prints its `goal_status` until it ends.
//!
//! `cargo run -p visroad-ros2 --example watch -- 0 /visroad 5 [waist=0.1 shoulder=-0.4 elbow=0.8]`

use std::time::{Duration, Instant};

use visroad_ros2::{Header, JointTrajectory, JointTrajectoryPoint, Ros2Client, Ros2Options};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: watch DOMAIN NAMESPACE SECONDS [JOINT=RADIANS...]";
    let domain_id: u16 = args.next().ok_or(usage)?.parse()?;
    let namespace = args.next().ok_or(usage)?;
    let seconds: f64 = args.next().ok_or(usage)?.parse()?;
    let mut goal = JointTrajectory {
        header: Header::default(),
        joint_names: Vec::new(),
        points: Vec::new(),
    };
    let mut positions = Vec::new();
    for a in args {
        let (name, rad) = a
            .split_once('=')
            .ok_or_else(|| format!("`{a}`: expected JOINT=RADIANS"))?;
        goal.joint_names.push(name.to_string());
        positions.push(rad.parse::<f64>().map_err(|e| format!("`{a}`: {e}"))?);
    }
    let client = Ros2Client::new(&Ros2Options {
        domain_id,
        namespace,
        node_name: "visroad_watch".into(),
    })?;
    println!("topics: {:?}", client.topics());
    if !positions.is_empty() {
        goal.points.push(JointTrajectoryPoint {
            positions,
            ..Default::default()
        });
        send(&client, &goal)?;
    }
    let (mut n_est, mut n_js, mut last_est, mut last_js) = (0, 0, None, None);
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < seconds {
        while let Some(e) = client.take_estimate()? {
            n_est += 1;
            last_est = Some(e);
        }
        while let Some(j) = client.take_joint_states()? {
            n_js += 1;
            last_js = Some(j);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    println!(
        "estimate: {:.1} Hz, last {last_est:?}",
        n_est as f64 / seconds
    );
    println!(
        "joint_states: {:.1} Hz, last {last_js:?}",
        n_js as f64 / seconds
    );
    Ok(())
}

/// Publishes `goal` (again every 3 s while nothing answers: discovery may
/// not have matched the daemon's reader yet) and prints its status lines
/// until one ends it.
fn send(client: &Ros2Client, goal: &JointTrajectory) -> Result<(), Box<dyn std::error::Error>> {
    let end = Instant::now() + Duration::from_secs(180);
    let mut sent: Option<Instant> = None;
    let mut answered = false;
    while Instant::now() < end {
        if !answered && sent.is_none_or(|t| t.elapsed() > Duration::from_secs(3)) {
            client.publish_goal(goal.clone())?;
            sent = Some(Instant::now());
        }
        if let Some(text) = client.take_goal_status()? {
            println!("goal_status: {text}");
            answered = true;
            if ["\"Done\"", "\"Rejected\"", "\"Aborted\"", "\"Halt\""]
                .iter()
                .any(|e| text.contains(e))
            {
                return Ok(());
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Err("no end to the goal within 180 s".into())
}
