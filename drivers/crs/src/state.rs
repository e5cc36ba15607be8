//! The driver's connection state (docs/crs-protocol.md §11). One command is in
//! flight at a time, so the state is a plain value the driver sets as it
//! goes: `Closed → Probing → AciHandshake → Syncing → Configuring → Idle ⇄
//! Busy → Moving → Idle`, with the side states an error or the controller
//! puts it in.

/// Where the link to the controller stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// No port open yet.
    Closed,
    /// A CR was sent to look for a prompt.
    Probing,
    /// Switching the controller from ACI to terminal mode.
    AciHandshake,
    /// Waiting for a prompt after the handshake.
    Syncing,
    /// `NOHELP`, `STATUS`, `SPEED`, the first `W2`.
    Configuring,
    /// Homed, powered, nothing in flight.
    Idle,
    /// A query or configuration command is in flight.
    Busy,
    /// A move was accepted and is being watched.
    Moving,
    /// A `HALT` was sent; re-read the position before moving again.
    Halted,
    /// The arm is unpowered (`LIMP` rows).
    Limp,
    /// The controller or the link failed; the code of the controller's
    /// error line when there was one.
    Fault(Option<u16>),
    /// The controller is not homed: only `HOME` moves it.
    NotHomed,
    /// The port is gone or the controller fell silent (or left a `HALT`
    /// unconfirmed): `connect` again, on the same port while it is open.
    Disconnected,
}

impl State {
    /// Whether a joint move may start from here (given a fresh position).
    pub fn allows_motion(self) -> bool {
        self == State::Idle
    }

    /// Whether queries (`W2`, `STATUS`) may be sent.
    pub fn allows_queries(self) -> bool {
        !matches!(
            self,
            State::Closed | State::Disconnected | State::Probing | State::AciHandshake
        )
    }
}
