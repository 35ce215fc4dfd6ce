//! Progress reporting and cancellation of a running experiment.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Receives progress from [`super::run`] (from several threads) and can cancel it.
///
/// `run` calls `set_total` once with the number of work units (trials or runs), then
/// `advance(n)` as `n` more units finish (an increment, not a running total), and polls
/// `is_cancelled` before each unit: once it returns true, `run` stops promptly with
/// [`super::ExperimentError::Cancelled`].
pub trait Progress: Sync {
    fn set_total(&self, total: u64);
    fn advance(&self, done: u64);
    fn is_cancelled(&self) -> bool;
}

/// Ignores progress; never cancels.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn set_total(&self, _total: u64) {}
    fn advance(&self, _done: u64) {}
    fn is_cancelled(&self) -> bool {
        false
    }
}

/// Counts progress in atomics and cancels on request; handy for tests and simple callers.
#[derive(Debug, Default)]
pub struct AtomicProgress {
    pub total: AtomicU64,
    pub done: AtomicU64,
    pub cancelled: AtomicBool,
}

impl AtomicProgress {
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// `(done, total)`.
    pub fn snapshot(&self) -> (u64, u64) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

impl Progress for AtomicProgress {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }
    fn advance(&self, done: u64) {
        self.done.fetch_add(done, Ordering::Relaxed);
    }
    fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}
