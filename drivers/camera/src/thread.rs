//! One thread per camera: the source is opened and read on its own thread
//! (a blocking V4L2 dequeue must not hold up the other camera), with all
//! asynchronous signals blocked there, and its frames come out of a bounded
//! channel. When the consumer falls behind, the newest frames are dropped
//! and counted; they show up as sequence gaps downstream.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use crate::frame::{Frame, FrameError, FrameSource};

/// A source running on its own thread.
pub struct CaptureThread {
    name: String,
    rx: Option<Receiver<Result<Frame, FrameError>>>,
    stop: Arc<AtomicBool>,
    overruns: Arc<AtomicU64>,
    handle: Option<JoinHandle<()>>,
}

impl CaptureThread {
    /// Starts a thread that runs `open` and then reads frames, keeping at
    /// most `capacity` frames in flight. Returns once the source is open, or
    /// with the error `open` gave.
    pub fn spawn<S, F>(thread_name: &str, capacity: usize, open: F) -> Result<Self, FrameError>
    where
        S: FrameSource,
        F: FnOnce() -> Result<S, FrameError> + Send + 'static,
    {
        let (tx, rx) = sync_channel(capacity.max(1));
        let (ready_tx, ready_rx) = sync_channel::<Result<String, FrameError>>(1);
        let stop = Arc::new(AtomicBool::new(false));
        let overruns = Arc::new(AtomicU64::new(0));
        let (stop2, overruns2) = (stop.clone(), overruns.clone());
        let handle = std::thread::Builder::new()
            .name(thread_name.to_string())
            .spawn(move || {
                block_async_signals();
                let source = match open() {
                    Ok(s) => {
                        let _ = ready_tx.send(Ok(s.name().to_string()));
                        s
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                pump(source, &tx, &stop2, &overruns2);
            })
            .map_err(|e| FrameError::Source {
                source_name: thread_name.to_string(),
                message: format!("cannot start the capture thread: {e}"),
            })?;
        let name = match ready_rx.recv() {
            Ok(Ok(name)) => name,
            Ok(Err(e)) => {
                let _ = handle.join();
                return Err(e);
            }
            Err(_) => {
                let _ = handle.join();
                return Err(FrameError::Source {
                    source_name: thread_name.to_string(),
                    message: "capture thread ended while opening its source".into(),
                });
            }
        };
        Ok(Self {
            name,
            rx: Some(rx),
            stop,
            overruns,
            handle: Some(handle),
        })
    }

    /// Frames dropped because the consumer was not reading fast enough.
    pub fn overruns(&self) -> u64 {
        self.overruns.load(Ordering::Relaxed)
    }

    /// A handle that ends capture from elsewhere while the thread is
    /// borrowed as a [`FrameSource`]: frames already queued still come out,
    /// then the end of the stream.
    pub fn stopper(&self) -> CaptureStopper {
        CaptureStopper(self.stop.clone())
    }
}

/// Ends a [`CaptureThread`]'s capture; see [`CaptureThread::stopper`].
#[derive(Debug, Clone)]
pub struct CaptureStopper(Arc<AtomicBool>);

impl CaptureStopper {
    pub fn stop(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

fn pump<S: FrameSource>(
    mut source: S,
    tx: &SyncSender<Result<Frame, FrameError>>,
    stop: &AtomicBool,
    overruns: &AtomicU64,
) {
    while !stop.load(Ordering::Relaxed) {
        match source.next_frame() {
            Ok(Some(frame)) => match tx.try_send(Ok(frame)) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) => {
                    let n = overruns.fetch_add(1, Ordering::Relaxed) + 1;
                    if n.is_power_of_two() {
                        tracing::warn!(
                            camera = source.name(),
                            dropped = n,
                            "consumer too slow; frames dropped"
                        );
                    }
                }
                Err(TrySendError::Disconnected(_)) => return,
            },
            Ok(None) => return,
            Err(e) => {
                // Blocking: an error must not be lost to a full channel.
                let _ = tx.send(Err(e));
                return;
            }
        }
    }
}

/// Signals go to other threads, so a blocking wait here is never interrupted.
fn block_async_signals() {
    // SAFETY: plain libc calls on a local, initialised signal set.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigfillset(&mut set);
        for sync_signal in [libc::SIGSEGV, libc::SIGBUS, libc::SIGFPE, libc::SIGILL] {
            libc::sigdelset(&mut set, sync_signal);
        }
        libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
    }
}

impl FrameSource for CaptureThread {
    fn name(&self) -> &str {
        &self.name
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
        match self.rx.as_ref().map(Receiver::recv) {
            Some(Ok(item)) => item.map(Some),
            Some(Err(_)) | None => Ok(None),
        }
    }
}

impl Drop for CaptureThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // Dropping the receiver wakes a thread blocked on a full channel.
        self.rx.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::PixelFormat;

    struct Counter {
        n: u64,
        limit: u64,
        fail_at: Option<u64>,
    }

    impl FrameSource for Counter {
        fn name(&self) -> &str {
            "counter"
        }
        fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
            if Some(self.n) == self.fail_at {
                return Err(FrameError::Source {
                    source_name: "counter".into(),
                    message: "unplugged".into(),
                });
            }
            if self.n == self.limit {
                return Ok(None);
            }
            self.n += 1;
            Ok(Some(Frame {
                seq: self.n,
                t_ns: self.n,
                format: PixelFormat::Gray8,
                width: 1,
                height: 1,
                data: vec![0],
            }))
        }
    }

    #[test]
    fn a_stopped_capture_still_hands_out_what_it_queued_then_ends() {
        let mut t = CaptureThread::spawn("cam-stop", 64, || {
            Ok(Counter {
                n: 0,
                limit: u64::MAX,
                fail_at: None,
            })
        })
        .unwrap();
        // Let it queue frames the consumer has not taken.
        while t.rx.as_ref().unwrap().iter().next().is_none() {}
        std::thread::sleep(std::time::Duration::from_millis(20));
        t.stopper().stop();
        let (mut last, mut after) = (1, 0);
        while let Some(f) = t.next_frame().unwrap() {
            assert!(f.seq > last, "in order");
            last = f.seq;
            after += 1;
        }
        // The queue was full (64) when the stop came.
        assert!(after >= 63, "{after} queued frames came out after the stop");
    }

    #[test]
    fn frames_come_through_in_order_then_the_end() {
        let mut t = CaptureThread::spawn("cam-test", 64, || {
            Ok(Counter {
                n: 0,
                limit: 50,
                fail_at: None,
            })
        })
        .unwrap();
        assert_eq!(t.name(), "counter");
        let seqs: Vec<u64> = std::iter::from_fn(|| t.next_frame().unwrap())
            .map(|f| f.seq)
            .collect();
        assert_eq!(seqs, (1..=50).collect::<Vec<_>>());
    }

    #[test]
    fn a_finite_source_on_its_thread_keeps_the_contract() {
        // Room for every frame: a full queue drops the newest (by design).
        let mut t = CaptureThread::spawn("cam-test", 64, || {
            Ok(Counter {
                n: 0,
                limit: 20,
                fail_at: None,
            })
        })
        .unwrap();
        let promise = crate::contract::Promise {
            width: 1,
            height: 1,
            format: PixelFormat::Gray8,
            frames: 100,
        };
        let seen = crate::contract::check(&mut t, &promise).unwrap();
        assert_eq!((seen.frames, seen.ended), (20, true));
    }

    #[test]
    fn open_and_read_errors_reach_the_consumer() {
        let e = CaptureThread::spawn::<Counter, _>("cam-test", 4, || {
            Err(FrameError::Source {
                source_name: "/dev/video9".into(),
                message: "no such device".into(),
            })
        })
        .err()
        .unwrap();
        assert!(e.to_string().contains("/dev/video9"), "{e}");
        let mut t = CaptureThread::spawn("cam-test", 64, || {
            Ok(Counter {
                n: 0,
                limit: 50,
                fail_at: Some(3),
            })
        })
        .unwrap();
        for _ in 0..3 {
            assert!(t.next_frame().unwrap().is_some());
        }
        assert!(
            t.next_frame()
                .unwrap_err()
                .to_string()
                .contains("unplugged")
        );
    }

    #[test]
    fn a_slow_consumer_loses_frames_counted_and_drop_does_not_hang() {
        let mut t = CaptureThread::spawn("cam-test", 2, || {
            Ok(Counter {
                n: 0,
                limit: u64::MAX,
                fail_at: None,
            })
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert!(t.next_frame().unwrap().is_some());
        assert!(t.overruns() > 0);
        drop(t);
    }
}
