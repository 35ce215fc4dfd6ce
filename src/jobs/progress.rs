//! Progress counters shared between a job running on a blocking thread and the task that
//! publishes and persists them.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use super::{JobProgress, Progress};

/// Counts a running job's work and tells it to stop on cancellation or shutdown.
#[derive(Debug)]
pub(crate) struct SharedProgress {
    done: AtomicU64,
    total: AtomicU64,
    cancel: Arc<AtomicBool>,
    shutdown: Arc<AtomicBool>,
}

impl SharedProgress {
    pub(crate) fn new(cancel: Arc<AtomicBool>, shutdown: Arc<AtomicBool>) -> Self {
        Self {
            done: AtomicU64::new(0),
            total: AtomicU64::new(0),
            cancel,
            shutdown,
        }
    }

    pub(crate) fn snapshot(&self) -> Progress {
        Progress {
            done: self.done.load(Ordering::Relaxed),
            total: self.total.load(Ordering::Relaxed),
        }
    }
}

impl JobProgress for SharedProgress {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }

    fn advance(&self, units: u64) {
        self.done.fetch_add(units, Ordering::Relaxed);
    }

    fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed) || self.shutdown.load(Ordering::Relaxed)
    }
}
