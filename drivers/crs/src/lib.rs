//! Everything that speaks to the CRS arm controller over RS-232.
//!
//! Profile N of `docs/crs-protocol.md`: RAPL-II terminal mode on a C500 (echo,
//! CR-terminated upper-case lines, the `\r\n>>` prompt, `W2`/`STATUS`
//! replies, absolute moves through `POINT`/`MOVE` in encoder pulses).
//!
//! - [`codec`]: framing, reply parsers and the command encoder, free of I/O;
//! - [`aci`]: the ACI → terminal handshake bytes;
//! - [`model`]: joint limits and per-model pulse tables;
//! - [`motion`]: the controller's motion profiles (synchronised and per
//!   joint), which the simulator executes and a planner times moves with;
//! - [`arm`]: the [`Arm`] trait a daemon drives (with `MockArm` under the
//!   `mocks` feature), and [`driver::CrsArm`], its Profile N implementation;
//! - [`transport`]: the byte pipe, over `serialport`; [`tap`] shows its
//!   bytes to a recorder or a test;
//! - [`sim`]: a simulated controller on a pseudo-terminal, paced at the baud
//!   rate, with fault injection;
//! - [`fixtures`]: the captured transcripts both ends are tested against;
//! - [`priority`]: real-time (or nice) scheduling for the threads that keep
//!   time on the line.
//!
//! The dialect lives in `codec` and the state machine in `driver`, so the
//! C500C's RAPL-3 `ash` shell or a helper program on the controller
//! (Profile H) would be another codec and driver behind the same `Arm`.

pub mod aci;
pub mod arm;
pub mod codec;
pub mod driver;
pub mod error;
pub mod fixtures;
pub mod model;
pub mod motion;
pub mod priority;
pub mod settings;
pub mod sim;
pub mod state;
pub mod tap;
pub mod transport;
pub mod units;

#[cfg(any(test, feature = "mocks"))]
pub use arm::MockArm;
pub use arm::{
    Arm, Beat, ControllerInfo, HaltSignal, Position, Progress, ProgressSink, StreamReport, Waypoint,
};
pub use driver::CrsArm;
pub use error::ArmError;
pub use model::{ArmModel, Coupling, JointSpec, LimitError, ModelError, PulseTable};
/// The serial crate this one is built on (its `SerialPort` trait names a pty).
pub use serialport;
pub use settings::{AciMode, Completion, DeadlineModel, DriverSettings};
pub use state::State;
pub use tap::{Direction, Tap, TapSink};
pub use transport::{LineSettings, SerialTransport, Transport, TransportError};
pub use units::{Degrees, Percent, Pulses};
