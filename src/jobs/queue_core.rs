//! What both queues are built on: the store, the job kinds by name, and the workers with
//! their wake-up signal and shutdown flag, with the operations that do not depend on where
//! a queue keeps its waiting jobs (deleting a finished job, counting jobs, shutting down).

use std::collections::HashMap;
use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use tokio::sync::Notify;
use tokio::sync::futures::Notified;
use tokio::task::JoinHandle;
use uuid::Uuid;

use super::progress::SharedProgress;
use super::timings::JobTimings;
use super::{JobKind, JobRecord, JobStore, QueueError};

/// The store, the kinds and the workers of a queue.
pub(crate) struct QueueCore {
    store: Arc<dyn JobStore>,
    kinds: HashMap<&'static str, Arc<dyn JobKind>>,
    work_available: Notify,
    shutdown: Arc<AtomicBool>,
    workers: Mutex<Vec<JoinHandle<()>>>,
    timings: JobTimings,
}

impl std::fmt::Debug for QueueCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QueueCore")
            .field("kinds", &self.kind_names())
            .finish_non_exhaustive()
    }
}

impl QueueCore {
    /// A core on `store` running `kinds`, without workers yet ([`Self::start_workers`]).
    pub(crate) fn new(store: Arc<dyn JobStore>, kinds: Vec<Arc<dyn JobKind>>) -> Self {
        Self {
            store,
            kinds: kinds.into_iter().map(|k| (k.name(), k)).collect(),
            work_available: Notify::new(),
            shutdown: Arc::new(AtomicBool::new(false)),
            workers: Mutex::new(Vec::new()),
            timings: JobTimings::default(),
        }
    }

    /// Run times of the jobs finished here.
    pub(crate) fn timings(&self) -> &JobTimings {
        &self.timings
    }

    pub(crate) fn store(&self) -> &Arc<dyn JobStore> {
        &self.store
    }

    /// Names of the registered kinds, for `Debug`.
    pub(crate) fn kind_names(&self) -> Vec<&'static str> {
        self.kinds.keys().copied().collect()
    }

    /// The kind a submission names.
    ///
    /// # Errors
    /// [`QueueError::UnknownKind`].
    pub(crate) fn kind(&self, name: &str) -> Result<&Arc<dyn JobKind>, QueueError> {
        self.kinds
            .get(name)
            .ok_or_else(|| QueueError::UnknownKind(name.to_owned()))
    }

    /// The kind of a stored job, or why it cannot run (the error its record gets).
    pub(crate) fn kind_of(&self, record: &JobRecord) -> Result<Arc<dyn JobKind>, String> {
        self.kinds
            .get(record.kind.as_str())
            .cloned()
            .ok_or_else(|| format!("unknown job kind '{}'", record.kind))
    }

    /// Spawns `count` workers, each the future `worker()` returns; [`Self::shutdown`]
    /// waits for them.
    pub(crate) fn start_workers<F>(&self, count: usize, mut worker: impl FnMut() -> F)
    where
        F: Future<Output = ()> + Send + 'static,
    {
        let handles = (0..count).map(|_| tokio::spawn(worker())).collect();
        *self.workers.lock().unwrap_or_else(|e| e.into_inner()) = handles;
    }

    /// Wakes one idle worker (new work was stored).
    pub(crate) fn wake_one(&self) {
        self.work_available.notify_one();
    }

    /// Resolves at the next [`Self::wake_one`] or shutdown; created before a worker looks
    /// for work, so that a wake-up in between is not lost.
    pub(crate) fn woken(&self) -> Notified<'_> {
        self.work_available.notified()
    }

    pub(crate) fn is_shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::SeqCst)
    }

    /// Progress counters for a job run here, which tell it to stop once `cancel` is set or
    /// the queue shuts down.
    pub(crate) fn progress(&self, cancel: &Arc<AtomicBool>) -> Arc<SharedProgress> {
        Arc::new(SharedProgress::new(
            Arc::clone(cancel),
            Arc::clone(&self.shutdown),
        ))
    }

    /// Deletes a finished job and everything stored with it.
    ///
    /// # Errors
    /// [`QueueError::NotFound`], [`QueueError::Unfinished`], the store's errors.
    pub(crate) async fn delete(&self, id: Uuid) -> Result<(), QueueError> {
        let record = self.store.get(id).await?.ok_or(QueueError::NotFound(id))?;
        if !record.status.is_finished() {
            return Err(QueueError::Unfinished {
                id,
                status: record.status,
            });
        }
        self.store.delete(id).await?;
        Ok(())
    }

    /// Jobs by status, for metrics (empty when the store does not answer).
    pub(crate) async fn counts_by_status(&self) -> Vec<(&'static str, usize)> {
        match self.store.counts().await {
            Ok(counts) => counts.into_iter().map(|(s, n)| (s.as_str(), n)).collect(),
            Err(error) => {
                tracing::warn!(%error, "counting jobs");
                Vec::new()
            }
        }
    }

    /// Sets the shutdown flag (running jobs see it through their progress), wakes every
    /// idle worker and waits for all of them to return.
    pub(crate) async fn shutdown(&self) {
        self.shutdown.store(true, Ordering::SeqCst);
        self.work_available.notify_waiters();
        let handles = std::mem::take(&mut *self.workers.lock().unwrap_or_else(|e| e.into_inner()));
        for handle in handles {
            let _ = handle.await;
        }
    }
}

/// The span of a job's work on a worker: its log lines name the job and, once
/// [`note_request`] ran, the request that submitted it.
pub(crate) fn job_span(id: Uuid) -> tracing::Span {
    tracing::info_span!("job", %id, request_id = tracing::field::Empty)
}

/// Records the id of the request that submitted `record` on the current job span.
pub(crate) fn note_request(record: &JobRecord) {
    if let Some(request_id) = &record.request_id {
        tracing::Span::current().record("request_id", request_id.as_str());
    }
}
