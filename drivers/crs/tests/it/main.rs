//! The CRS crate's integration tests, one binary: the captured transcripts
//! (golden), properties of the codec, and the driver against the simulated
//! controller on a pseudo-terminal (motion and injected faults). Shared
//! set-up is in [`common`].

mod common;
mod golden;
mod properties;
mod pty_faults;
mod pty_motion;
