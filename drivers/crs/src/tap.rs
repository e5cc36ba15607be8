//! A transport that shows every byte it carries to a [`TapSink`]: the
//! daemon records the serial line to MCAP through it, and the pty tests
//! check what the driver sent. One tap for both, so what a test asserts
//! about the wire is what a recording shows.

use std::time::Duration;

use crate::transport::{Transport, TransportError};

/// Which way bytes went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Written by the driver.
    Sent,
    /// Read from the controller.
    Received,
}

/// Where a [`Tap`] reports the bytes; called on the driver's thread, so it
/// must be quick (queue, do not write files).
pub trait TapSink: Send {
    fn bytes(&self, dir: Direction, bytes: &[u8]);
}

/// `inner` with every byte written and read shown to a sink.
pub struct Tap<T> {
    inner: T,
    sink: Box<dyn TapSink>,
}

impl<T> Tap<T> {
    pub fn new(inner: T, sink: Box<dyn TapSink>) -> Self {
        Self { inner, sink }
    }
}

impl<T: Transport> Transport for Tap<T> {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.sink.bytes(Direction::Sent, bytes);
        self.inner.write_all(bytes)
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let n = self.inner.read(buf, timeout)?;
        if n > 0 {
            self.sink.bytes(Direction::Received, &buf[..n]);
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    /// Replies with a fixed line to every read.
    struct Echo;

    impl Transport for Echo {
        fn write_all(&mut self, _: &[u8]) -> Result<(), TransportError> {
            Ok(())
        }
        fn read(&mut self, buf: &mut [u8], _: Duration) -> Result<usize, TransportError> {
            buf[..3].copy_from_slice(b">>\n");
            Ok(3)
        }
    }

    type Log = Arc<Mutex<Vec<(Direction, Vec<u8>)>>>;

    struct Collect(Log);

    impl TapSink for Collect {
        fn bytes(&self, dir: Direction, bytes: &[u8]) {
            self.0.lock().unwrap().push((dir, bytes.to_vec()));
        }
    }

    #[test]
    fn shows_both_directions_in_order() {
        let log = Log::default();
        let mut tap = Tap::new(Echo, Box::new(Collect(log.clone())));
        tap.write_all(b"W2\r").unwrap();
        let mut buf = [0u8; 8];
        assert_eq!(tap.read(&mut buf, Duration::ZERO).unwrap(), 3);
        assert_eq!(
            *log.lock().unwrap(),
            vec![
                (Direction::Sent, b"W2\r".to_vec()),
                (Direction::Received, b">>\n".to_vec())
            ]
        );
    }
}
