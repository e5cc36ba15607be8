//! A ROS 2 node for the visroad daemon, in pure Rust: `ros2-client` over
//! RustDDS, so no ROS installation is needed on the machine. It publishes
//! `sensor_msgs/JointState` (the controller's reading and the cameras'
//! estimate), takes goals as `trajectory_msgs/JointTrajectory` and reports
//! what becomes of them as `std_msgs/String`. It knows nothing of visroad:
//! the daemon decides what the messages hold.

mod msgs;
mod node;

pub use msgs::{Duration, Header, JointState, JointTrajectory, JointTrajectoryPoint, Time};
pub use node::{Ros2Client, Ros2Error, Ros2Node, Ros2Options, Topics};
