//! The [`FrameSource`] contract, as one check every implementation is run
//! through (V4L2 capture, the capture thread, recording playback, the
//! simulator's cameras): a consumer may rely on exactly this, whatever is
//! behind the trait.
//!
//! - the name is not empty;
//! - every frame validates, in the stated format and size;
//! - sequence numbers and capture timestamps strictly increase;
//! - a finite source ends with `Ok(None)`, and stays ended: every later
//!   call is `Ok(None)` too, never a frame or an error.
//!
//! The check returns what it saw, or the first broken promise, so a test
//! states its own expectations about counts and errors beside it.

use crate::frame::{FrameError, FrameSource, PixelFormat};

/// What a source under test says it delivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Promise {
    pub width: u32,
    pub height: u32,
    pub format: PixelFormat,
    /// Frames to read before stopping, for an endless source; a finite
    /// source must end within this many.
    pub frames: usize,
}

/// How a source behaved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seen {
    pub frames: usize,
    /// The source ended (`Ok(None)`) within `Promise::frames`.
    pub ended: bool,
}

/// A promise the source broke, with the frame it broke it at.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Broken {
    #[error("the source has an empty name")]
    NoName,
    #[error("frame {index} of {name}: {message}")]
    Frame {
        name: String,
        index: usize,
        message: String,
    },
    #[error("{name} ended after {frames} frames, then gave {after}")]
    Reopened {
        name: String,
        frames: usize,
        after: String,
    },
}

/// Calls after the end that must all be `Ok(None)`.
const CALLS_AFTER_END: usize = 3;

/// Reads `source` under `promise`; a source error is returned as is (the
/// caller knows which errors its source documents).
pub fn check(source: &mut dyn FrameSource, promise: &Promise) -> Result<Seen, Outcome> {
    let name = source.name().to_string();
    if name.is_empty() {
        return Err(Outcome::Broken(Broken::NoName));
    }
    let broken = |index: usize, message: String| {
        Outcome::Broken(Broken::Frame {
            name: name.clone(),
            index,
            message,
        })
    };
    let mut last: Option<(u64, u64)> = None;
    let mut frames = 0;
    while frames < promise.frames {
        let Some(f) = source.next_frame().map_err(Outcome::Source)? else {
            for _ in 0..CALLS_AFTER_END {
                let after = match source.next_frame() {
                    Ok(None) => continue,
                    Ok(Some(f)) => format!("frame seq {}", f.seq),
                    Err(e) => format!("the error {e}"),
                };
                return Err(Outcome::Broken(Broken::Reopened {
                    name: name.clone(),
                    frames,
                    after,
                }));
            }
            return Ok(Seen {
                frames,
                ended: true,
            });
        };
        f.validate().map_err(|e| broken(frames, e.to_string()))?;
        let stated = (promise.width, promise.height, promise.format);
        if (f.width, f.height, f.format) != stated {
            return Err(broken(
                frames,
                format!(
                    "{}x{} {:?}, stated {}x{} {:?}",
                    f.width, f.height, f.format, stated.0, stated.1, stated.2
                ),
            ));
        }
        if let Some((seq, t_ns)) = last
            && (f.seq <= seq || f.t_ns <= t_ns)
        {
            return Err(broken(
                frames,
                format!(
                    "seq {} at {} ns after seq {seq} at {t_ns} ns: both must increase",
                    f.seq, f.t_ns
                ),
            ));
        }
        last = Some((f.seq, f.t_ns));
        frames += 1;
    }
    Ok(Seen {
        frames,
        ended: false,
    })
}

/// Why [`check`] stopped short.
#[derive(Debug, thiserror::Error)]
pub enum Outcome {
    #[error(transparent)]
    Broken(Broken),
    #[error("the source failed: {0}")]
    Source(FrameError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Frame;

    /// Yields `frames` as given, then ends (or, `reopen`, starts again).
    struct Scripted {
        frames: Vec<Frame>,
        reopen: bool,
        at: usize,
    }

    impl FrameSource for Scripted {
        fn name(&self) -> &str {
            "scripted"
        }
        fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
            self.at += 1;
            match self.frames.get(self.at - 1) {
                Some(f) => Ok(Some(f.clone())),
                None if self.reopen && self.at > self.frames.len() + 1 => {
                    Ok(self.frames.first().cloned())
                }
                None => Ok(None),
            }
        }
    }

    fn frame(seq: u64, t_ns: u64) -> Frame {
        Frame {
            seq,
            t_ns,
            format: PixelFormat::Gray8,
            width: 2,
            height: 1,
            data: vec![0, 1],
        }
    }

    const PROMISE: Promise = Promise {
        width: 2,
        height: 1,
        format: PixelFormat::Gray8,
        frames: 10,
    };

    fn run(frames: Vec<Frame>, reopen: bool) -> Result<Seen, Outcome> {
        check(
            &mut Scripted {
                frames,
                reopen,
                at: 0,
            },
            &PROMISE,
        )
    }

    #[test]
    fn a_well_behaved_source_passes_and_ends() {
        let seen = run(vec![frame(1, 10), frame(2, 20), frame(4, 21)], false).unwrap();
        assert_eq!(
            seen,
            Seen {
                frames: 3,
                ended: true
            }
        );
    }

    #[test]
    fn a_repeated_timestamp_or_sequence_breaks_it() {
        for frames in [
            vec![frame(1, 10), frame(2, 10)],
            vec![frame(1, 10), frame(1, 11)],
        ] {
            let e = run(frames, false).unwrap_err();
            assert!(
                matches!(e, Outcome::Broken(Broken::Frame { index: 1, .. })),
                "{e}"
            );
        }
    }

    #[test]
    fn a_frame_of_another_size_or_a_short_buffer_breaks_it() {
        let mut wide = frame(1, 1);
        wide.width = 3;
        wide.data = vec![0; 3];
        let mut short = frame(1, 1);
        short.data.pop();
        for f in [wide, short] {
            assert!(matches!(
                run(vec![f], false).unwrap_err(),
                Outcome::Broken(Broken::Frame { index: 0, .. })
            ));
        }
    }

    #[test]
    fn a_source_that_starts_again_after_its_end_breaks_it() {
        let e = run(vec![frame(1, 1)], true).unwrap_err();
        assert!(
            matches!(e, Outcome::Broken(Broken::Reopened { frames: 1, .. })),
            "{e}"
        );
    }
}
