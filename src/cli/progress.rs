//! Progress bars on stderr for long work (hidden with --quiet or when stderr
//! is not a terminal).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use visroad::learn::progress::{ProgressObserver, ProgressTask};

/// A bar counting `len` items of `what`.
pub fn bar(len: u64, what: &str, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if quiet {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({per_sec}, eta {eta})")
            .expect("static template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// A spinner for work of unknown length, showing `what` and a message.
pub fn spinner(what: &str, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    if quiet {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb.set_style(
        ProgressStyle::with_template("{spinner} {prefix:>12} {elapsed} {msg}")
            .expect("static template"),
    );
    pb.set_prefix(what.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    pb
}

/// Draws the library's progress reports ([`visroad::learn::progress`]) as bars.
pub struct Bars {
    pub quiet: bool,
}

impl ProgressObserver for Bars {
    fn start(&self, label: &str, len: u64) -> Box<dyn ProgressTask> {
        Box::new(Task(bar(len, label, self.quiet)))
    }
}

struct Task(ProgressBar);

impl ProgressTask for Task {
    fn set(&self, pos: u64, message: &str) {
        self.0.set_position(pos);
        self.0.set_message(message.to_string());
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
