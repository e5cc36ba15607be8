//! `visroad daemon`: where cameras, learning, planning and the arm meet.
//!
//! Threads: one per camera, one for estimation, one owning the serial port,
//! one owning the iceoryx2 node ([`ipc_server`]); tokio runs the control
//! plane between them over bounded channels. [`health`] gates the systemd
//! watchdog on every thread's heartbeat.

pub mod health;
pub mod ipc_server;
pub mod notify;
