//! Progress counters shared between a job running on a blocking thread and the task that
//! publishes and persists them.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use super::{JobProgress, Progress};

/// Counts a running job's work and tells it to stop on cancellation or shutdown.
#[derive(Debug)]
pub(crate) struct SharedProgress {
    done: AtomicU64,
    total: AtomicU64,
    stage: Mutex<Option<&'static str>>,
    cancel: Arc<AtomicBool>,
    shutdown: Arc<AtomicBool>,
}

impl SharedProgress {
    pub(crate) fn new(cancel: Arc<AtomicBool>, shutdown: Arc<AtomicBool>) -> Self {
        Self {
            done: AtomicU64::new(0),
            total: AtomicU64::new(0),
            stage: Mutex::new(None),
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

    /// The stage the job last named.
    pub(crate) fn stage(&self) -> Option<&'static str> {
        *self.stage.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl JobProgress for SharedProgress {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }

    fn set_stage(&self, stage: &'static str) {
        *self.stage.lock().unwrap_or_else(|e| e.into_inner()) = Some(stage);
    }

    fn advance(&self, units: u64) {
        self.done.fetch_add(units, Ordering::Relaxed);
    }

    fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed) || self.shutdown.load(Ordering::Relaxed)
    }
}
