//! Scheduling priority for the threads a moving arm depends on, so that
//! CPU-bound work beside them on a busy machine cannot delay them.
//!
//! [`raise_this_thread`] is for the threads that keep time on the serial
//! line: the daemon's serial thread (it must put `HALT` on the wire within
//! 50 ms of a decision) and the simulated controller's line thread (which
//! stands in for a controller that no load on this machine can slow down).
//! Both sleep in bounded waits and never spin, so a real-time policy
//! cannot starve the machine. It tries `SCHED_FIFO` at a low real-time
//! priority (needs `CAP_SYS_NICE` or an `RLIMIT_RTPRIO` that allows it, and
//! no `RestrictRealtime=`), then a negative nice value.
//!
//! [`nice_this_thread`] is for the threads that compute (capture,
//! estimation, the control plane): a negative nice value only, never real
//! time. Nice needs `CAP_SYS_NICE` or `RLIMIT_NICE` (systemd's
//! `LimitNICE=`). Where neither is allowed the thread runs as it was and
//! the caller logs why. Only the calling thread changes (threads it starts
//! later inherit its nice value).

/// Real-time priority asked for (1 is the lowest `SCHED_FIFO` level).
const FIFO_PRIORITY: i32 = 10;
/// Nice value asked for when real time is refused.
const NICE: i32 = -10;

/// What the calling thread got.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Priority {
    /// `SCHED_FIFO` at this priority.
    Fifo(i32),
    /// The default policy at this nice value (real time was refused).
    Nice(i32),
    /// Neither was allowed: the OS errors for each.
    Unchanged { fifo: String, nice: String },
}

/// Raises the calling thread's priority as far as it is allowed (see the
/// module doc).
pub fn raise_this_thread() -> Priority {
    let param = libc::sched_param {
        sched_priority: FIFO_PRIORITY,
    };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
        return Priority::Fifo(FIFO_PRIORITY);
    }
    let fifo = std::io::Error::last_os_error().to_string();
    match nice_this_thread() {
        Ok(n) => Priority::Nice(n),
        Err(nice) => Priority::Unchanged { fifo, nice },
    }
}

/// Sets the calling thread's nice value to -10; the OS error if refused.
pub fn nice_this_thread() -> Result<i32, String> {
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    // SAFETY: setpriority on our own thread id; Linux applies it to that thread only.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, NICE) } == 0 {
        Ok(NICE)
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever the privileges, the call answers and the thread goes on;
    /// what it reports matches what the OS says the thread now has.
    #[test]
    fn the_priority_reported_is_the_one_in_force() {
        let got = std::thread::spawn(|| {
            let p = raise_this_thread();
            // SAFETY: querying the calling thread.
            let policy = unsafe { libc::sched_getscheduler(0) };
            let tid = unsafe { libc::gettid() };
            // SAFETY: reading our own thread's nice value.
            let nice = unsafe { libc::getpriority(libc::PRIO_PROCESS, tid as libc::id_t) };
            (p, policy, nice)
        })
        .join()
        .unwrap();
        match got {
            (Priority::Fifo(p), policy, _) => {
                assert_eq!((p, policy), (FIFO_PRIORITY, libc::SCHED_FIFO))
            }
            (Priority::Nice(n), policy, nice) => {
                assert_eq!((n, policy, nice), (NICE, libc::SCHED_OTHER, NICE))
            }
            (Priority::Unchanged { fifo, nice }, policy, _) => {
                assert!(!fifo.is_empty() && !nice.is_empty());
                assert_eq!(policy, libc::SCHED_OTHER);
            }
        }
    }

    #[test]
    fn a_nice_thread_gets_nice_minus_ten_and_no_real_time() {
        let (got, policy, nice) = std::thread::spawn(|| {
            let got = nice_this_thread();
            // SAFETY: querying the calling thread.
            let policy = unsafe { libc::sched_getscheduler(0) };
            let tid = unsafe { libc::gettid() };
            // SAFETY: reading our own thread's nice value.
            let nice = unsafe { libc::getpriority(libc::PRIO_PROCESS, tid as libc::id_t) };
            (got, policy, nice)
        })
        .join()
        .unwrap();
        assert_eq!(policy, libc::SCHED_OTHER);
        match got {
            Ok(n) => assert_eq!((n, nice), (NICE, NICE)),
            Err(e) => assert!(!e.is_empty() && nice != NICE, "{e}"),
        }
    }
}
