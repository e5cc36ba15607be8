//! `visroad daemon`: where cameras, learning, planning and the arm meet.
//!
//! Threads: one per camera ([`crate::rig`] opens them), one for estimation ([`estimator`]),
//! one owning the serial port ([`serial`]), one owning the iceoryx2 node
//! ([`ipc_server`]), one turning goal requests into goal angles
//! ([`goal_worker`]); tokio runs the control plane between them
//! ([`control`], deciding through the sans-IO [`control_core`]) over
//! bounded channels, and halts reach the serial thread through the
//! [`halt_gate`]. [`health`] gates the systemd
//! watchdog ([`notify`]) on every thread's heartbeat; [`run`] starts and
//! stops it all; [`client`] is the other end, for `visroad goal`, `watch`
//! and `halt`, and [`bridge`] lends it to other users over a Unix socket. [`taps`] hands what the threads see and do to the recording
//! ([`recorder`]) and the live view ([`live`]), in [`session`]'s words.

pub mod bridge;
pub mod client;
pub mod control;
pub mod control_core;
pub mod divergence;
pub mod dry_arm;
pub mod dry_log;
pub mod dry_run;
pub mod estimator;
pub mod goal_input;
pub mod goal_worker;
pub mod halt_gate;
pub mod health;
pub mod ipc_server;
pub mod live;
pub mod notify;
pub mod recorder;
pub mod ros2;
pub mod run;
pub mod serial;
pub mod session;
pub mod taps;

// Estimates and goals cross the wire in fixed arrays: the wire crate's
// length must hold every arm the program can describe.
const _: () = assert!(visroad_ipc::MAX_JOINTS >= crate::kinematics::MAX_JOINTS);
