//! The progress bar of batch commands: drawn on stderr, and only when stderr is a terminal.

use heavyhaul::parallel::{Progress, ProgressHandle};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, total: usize) {
        self.0.set_length(total as u64);
    }
    fn job_done(&self, label: &str) {
        self.0.inc(1);
        self.0.set_message(label.to_string());
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// A progress bar for a batch of runs, or none when stderr is not a terminal.
pub fn terminal_bar() -> ProgressHandle {
    if !std::io::stderr().is_terminal() {
        return ProgressHandle::default();
    }
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs  {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    ProgressHandle::new(Bar(bar))
}
