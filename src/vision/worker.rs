//! The front end's second thread: a thread kept for the front end's life
//! that runs one borrowed closure at a time while the calling thread runs
//! another, as `std::thread::scope` would, without starting a thread per
//! frame pair. Measured here (`bench vision`, pairs 3 ms apart): a job
//! handed to a 1-thread rayon pool from outside it started only once the
//! caller waited for it (1.06 ms after the hand-off), one handed to this
//! thread 58 µs after; a thread started per pair begins 0.12 ms after the
//! spawn on an idle machine and 1.8 ms behind a busy core.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

/// A borrowed job with its lifetime erased (see [`Worker::join`]).
struct Job(*mut (dyn FnMut() + Send + 'static));

// SAFETY: the closure behind the pointer is `Send`, and `Worker::join`
// keeps it alive and untouched by its owner until the worker has finished
// with it.
unsafe impl Send for Job {}

type Outcome = Result<(), Box<dyn Any + Send>>;

/// One parked thread that runs jobs for [`join`](Self::join).
pub struct Worker {
    jobs: Option<SyncSender<Job>>,
    done: Receiver<Outcome>,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread, named `name`.
    pub fn new(name: &str) -> std::io::Result<Self> {
        let (jobs, inbox) = sync_channel::<Job>(1);
        let (outcome, done) = sync_channel::<Outcome>(1);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                for Job(f) in inbox {
                    // SAFETY: `join` blocks until this outcome is sent, so
                    // the closure is alive and not otherwise borrowed.
                    let f = unsafe { &mut *f };
                    if outcome.send(catch_unwind(AssertUnwindSafe(f))).is_err() {
                        return;
                    }
                }
            })?;
        Ok(Self {
            jobs: Some(jobs),
            done,
            thread: Some(thread),
        })
    }

    /// Runs `there` on the worker while this thread runs `here`; returns
    /// both results once both are done. A panic in either is resumed here,
    /// after the worker has finished.
    pub fn join<A, B: Send>(
        &self,
        here: impl FnOnce() -> A,
        there: impl FnOnce() -> B + Send,
    ) -> (A, B) {
        let mut there = Some(there);
        let mut result = None;
        let mut job = || result = there.take().map(|f| f());
        let job: &mut (dyn FnMut() + Send + '_) = &mut job;
        // SAFETY: only the lifetime is erased. The worker is done with the
        // job before this function returns or unwinds: `Wait` receives its
        // outcome, and on a panic in `here` its drop does the same.
        let job: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(job) };
        let jobs = self.jobs.as_ref().expect("the worker lives until dropped");
        jobs.send(Job(job))
            .expect("the worker thread outlives its jobs");
        let wait = Wait(&self.done);
        let a = here();
        let outcome = wait.finish();
        match outcome {
            Ok(()) => (a, result.expect("the job ran")),
            Err(panic) => resume_unwind(panic),
        }
    }
}

/// Waits for the worker's outcome, also when dropped by an unwinding panic.
struct Wait<'a>(&'a Receiver<Outcome>);

impl Wait<'_> {
    fn finish(self) -> Outcome {
        let outcome = self.0.recv().expect("the worker reports every job");
        std::mem::forget(self);
        outcome
    }
}

impl Drop for Wait<'_> {
    fn drop(&mut self) {
        let _ = self.0.recv();
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the queue ends the thread's loop.
        self.jobs.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_halves_run_on_borrowed_data_and_give_their_results() {
        let w = Worker::new("test worker").unwrap();
        let mut left = vec![1, 2, 3];
        let mut right = vec![10, 20];
        for round in 0..100 {
            let (a, b) = w.join(
                || {
                    left.push(round);
                    left.len()
                },
                || {
                    right.push(round);
                    std::thread::current().name().map(str::to_owned)
                },
            );
            assert_eq!(a, 4 + round as usize);
            assert_eq!(b.as_deref(), Some("test worker"));
        }
        assert_eq!(right.len(), 102);
    }

    #[test]
    fn a_panic_on_either_side_reaches_the_caller_and_the_worker_survives() {
        let w = Worker::new("test worker").unwrap();
        let there = catch_unwind(AssertUnwindSafe(|| w.join(|| 1, || panic!("worker side"))));
        assert!(there.is_err());
        let mut touched = false;
        let here = catch_unwind(AssertUnwindSafe(|| {
            w.join(
                || panic!("caller side"),
                || {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                    touched = true;
                },
            )
        }));
        assert!(here.is_err());
        // The caller's unwinding waited for the worker's half.
        assert!(touched);
        assert_eq!(w.join(|| 2, || 3), (2, 3));
    }
}
