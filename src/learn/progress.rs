//! How long fits tell the outside world how far they are: an observer the
//! program installs once (the command line draws progress bars from it),
//! so that learning code knows nothing of terminals. With none installed,
//! reports go nowhere.

use std::sync::OnceLock;

/// Receives progress reports of iterative fits.
pub trait ProgressObserver: Send + Sync {
    /// Work labelled `label` of at most `len` steps starts; the returned
    /// task takes its reports.
    fn start(&self, label: &str, len: u64) -> Box<dyn ProgressTask>;
}

/// One piece of work being reported on.
pub trait ProgressTask {
    /// `pos` steps done; `message` says what the work reports now.
    fn set(&self, pos: u64, message: &str);
    /// The work has ended (by convergence, error or its step cap).
    fn finish(&self);
}

static OBSERVER: OnceLock<Box<dyn ProgressObserver>> = OnceLock::new();

/// Installs the process's observer; a second call is ignored (returns false).
pub fn observe(observer: Box<dyn ProgressObserver>) -> bool {
    OBSERVER.set(observer).is_ok()
}

/// Reports on work of `len` steps to the installed observer, if any.
pub(crate) fn start(label: &str, len: u64) -> Option<Box<dyn ProgressTask>> {
    OBSERVER.get().map(|o| o.start(label, len))
}
