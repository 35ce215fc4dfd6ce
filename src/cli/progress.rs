//! The progress bar of the long-running subcommands, on standard error: the progress sink
//! of an experiment and of a job.

use indicatif::{ProgressBar, ProgressStyle};
use trilab::experiments::Progress;
use trilab::jobs::JobProgress;

/// An indicatif bar: done and total units, the stage as its message.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar of unknown length, drawn unless `quiet`.
    pub fn new(quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(0)
        };
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} ({eta}) {msg}",
        ) {
            bar.set_style(style);
        }
        Self(bar)
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Progress for Bar {
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, done: u64) {
        self.0.inc(done);
    }
    fn is_cancelled(&self) -> bool {
        false
    }
}

impl JobProgress for Bar {
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, units: u64) {
        self.0.inc(units);
    }
    fn set_stage(&self, stage: &'static str) {
        self.0.set_message(stage);
    }
    fn is_cancelled(&self) -> bool {
        false
    }
}
