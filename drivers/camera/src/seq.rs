//! Per-stream bookkeeping every consumer of frames needs: timestamps must
//! strictly increase, and gaps in the sequence numbers are dropped frames.

use crate::frame::{Frame, FrameError};

/// Watches one stream's sequence numbers and timestamps.
#[derive(Debug, Clone, Default)]
pub struct SeqTracker {
    last: Option<(u64, u64)>,
    frames: u64,
    dropped: u64,
}

impl SeqTracker {
    /// Checks `frame` against the previous one of the same stream and
    /// returns how many frames are missing between them.
    pub fn observe(&mut self, source_name: &str, frame: &Frame) -> Result<u64, FrameError> {
        let gap = match self.last {
            Some((_, prev_ns)) if frame.t_ns <= prev_ns => {
                return Err(FrameError::NonMonotonic {
                    source_name: source_name.to_string(),
                    prev_ns,
                    t_ns: frame.t_ns,
                });
            }
            // A sequence that does not grow means the source restarted its count.
            Some((prev_seq, _)) if frame.seq > prev_seq => frame.seq - prev_seq - 1,
            _ => 0,
        };
        self.last = Some((frame.seq, frame.t_ns));
        self.frames += 1;
        self.dropped += gap;
        Ok(gap)
    }

    /// Frames seen so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames missing from the sequence so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::PixelFormat;

    fn f(seq: u64, t_ns: u64) -> Frame {
        Frame {
            seq,
            t_ns,
            format: PixelFormat::Gray8,
            width: 1,
            height: 1,
            data: vec![0],
        }
    }

    #[test]
    fn counts_gaps_and_refuses_time_going_backwards() {
        let mut t = SeqTracker::default();
        assert_eq!(t.observe("cam", &f(0, 10)).unwrap(), 0);
        assert_eq!(t.observe("cam", &f(1, 20)).unwrap(), 0);
        assert_eq!(t.observe("cam", &f(4, 50)).unwrap(), 2);
        let e = t.observe("cam", &f(5, 50)).unwrap_err().to_string();
        assert!(e.contains("cam") && e.contains("monotonic"), "{e}");
        assert_eq!(
            t.observe("cam", &f(0, 60)).unwrap(),
            0,
            "a restarted count is no gap"
        );
        assert_eq!((t.frames(), t.dropped()), (4, 2));
    }
}
