//! The byte pipe under the driver: a trait (so the codec and state machine
//! run over anything) and its `serialport` implementation. A read timeout
//! bounds one call only; the driver bounds whole operations with deadlines.

use std::io::{ErrorKind, Read, Write};
use std::time::Duration;

pub use serialport::{FlowControl, Parity, StopBits};
use serialport::{SerialPort, TTYPort};

/// A failure of the port itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransportError {
    #[error("cannot open serial port {port}: {message}")]
    Open { port: String, message: String },
    #[error("serial port closed (device gone or the other end hung up)")]
    Closed,
    #[error("serial port I/O: {0}")]
    Io(String),
}

/// Bytes in and out, with a timeout per read.
pub trait Transport: Send {
    /// Sends all of `bytes`.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Reads what arrives within `timeout`; `Ok(0)` when nothing did.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;
}

/// Line settings: 8 data bits always (Profile N); the rest configurable.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSettings {
    /// Prefer `/dev/serial/by-id/...`: `ttyUSBn` numbers move.
    pub port: String,
    pub baud: u32,
    pub parity: Parity,
    pub stop_bits: StopBits,
    pub flow_control: FlowControl,
    /// Longest single write.
    pub write_timeout: Duration,
}

/// A serial port (or a pseudo-terminal) as a [`Transport`].
pub struct SerialTransport {
    port: TTYPort,
    timeout: Duration,
    write_timeout: Duration,
}

impl SerialTransport {
    /// Opens the port exclusively in raw mode.
    pub fn open(s: &LineSettings) -> Result<Self, TransportError> {
        let port = serialport::new(&s.port, s.baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(s.parity)
            .stop_bits(s.stop_bits)
            .flow_control(s.flow_control)
            .timeout(s.write_timeout)
            .open_native()
            .map_err(|e| TransportError::Open {
                port: s.port.clone(),
                message: e.to_string(),
            })?;
        Ok(Self::from_port(port, s.write_timeout))
    }

    /// Wraps an open port, e.g. one end of `TTYPort::pair()`.
    pub fn from_port(port: TTYPort, write_timeout: Duration) -> Self {
        Self {
            timeout: port.timeout(),
            port,
            write_timeout,
        }
    }

    fn set_timeout(&mut self, t: Duration) -> Result<(), TransportError> {
        if t != self.timeout {
            self.port
                .set_timeout(t)
                .map_err(|e| TransportError::Io(e.to_string()))?;
            self.timeout = t;
        }
        Ok(())
    }
}

fn io_error(e: std::io::Error) -> TransportError {
    match e.kind() {
        ErrorKind::BrokenPipe | ErrorKind::UnexpectedEof | ErrorKind::NotConnected => {
            TransportError::Closed
        }
        _ => TransportError::Io(e.to_string()),
    }
}

impl Transport for SerialTransport {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.set_timeout(self.write_timeout)?;
        self.port.write_all(bytes).map_err(io_error)?;
        self.port.flush().map_err(io_error)
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        self.set_timeout(timeout)?;
        match self.port.read(buf) {
            // A serial port returns 0 only when the device is gone (USB unplug).
            Ok(0) => Err(TransportError::Closed),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == ErrorKind::TimedOut => Ok(0),
            Err(e) if e.kind() == ErrorKind::Interrupted => Ok(0),
            Err(e) => Err(io_error(e)),
        }
    }
}
