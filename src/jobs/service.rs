//! What the API asks of a job queue, whichever runs it: [`super::JobQueue`] (one process,
//! any store) or [`super::SharedQueue`] (replicas sharing PostgreSQL).

use std::collections::BTreeMap;
use std::sync::Arc;

use futures::future::BoxFuture;
use tokio::sync::watch;
use uuid::Uuid;

use super::{
    Document, IdempotencyKey, Insertion, JobRecord, JobStore, JobTimings, Notification, QueueError,
    StoreError,
};

/// A job to store and queue.
#[derive(Debug, Clone, PartialEq)]
pub struct Submission {
    /// The job kind's name.
    pub kind: String,
    /// The (already validated) input document.
    pub input: Document,
    /// With a key, submitting the same again within its lifetime gives the first job.
    pub idempotency: Option<IdempotencyKey>,
    /// The submitter's name and labels of the job.
    pub name: Option<String>,
    pub labels: BTreeMap<String, String>,
    /// The submitting request's id, for the job's log lines.
    pub request_id: Option<String>,
    /// Where to announce the job's end.
    pub notify: Option<Notification>,
}

impl Submission {
    /// A submission without an idempotency key.
    pub fn new(kind: &str, input: Document) -> Self {
        Self {
            kind: kind.to_owned(),
            input,
            idempotency: None,
            name: None,
            labels: BTreeMap::new(),
            request_id: None,
            notify: None,
        }
    }

    /// The record of the new job.
    pub(crate) fn record(&self) -> JobRecord {
        let mut record = JobRecord::new(&self.kind);
        record.idempotency = self.idempotency.clone();
        record.name = self.name.clone();
        record.labels = self.labels.clone();
        record.request_id = self.request_id.clone();
        record.notify = self.notify.clone();
        record
    }
}

/// The answer to a submission with `key` of `kind` when `existing` holds the key: that job
/// for the same submission, [`QueueError::KeyReused`] for another.
pub(crate) fn replay(
    kind: &str,
    key: &IdempotencyKey,
    existing: JobRecord,
) -> Result<JobRecord, QueueError> {
    match &existing.idempotency {
        Some(held) if held.same_submission(key) && existing.kind == kind => Ok(existing),
        _ => Err(QueueError::KeyReused {
            key: key.key.clone(),
        }),
    }
}

/// What a submission of `kind` with `key` gets from the store's `inserted`: `None` when its
/// job was stored, the earlier job of the same submission, or the error.
pub(crate) fn settle(
    kind: &str,
    key: Option<IdempotencyKey>,
    inserted: Insertion,
) -> Result<Option<JobRecord>, QueueError> {
    match (inserted, key) {
        (Insertion::Stored, _) => Ok(None),
        (Insertion::Existing(existing), Some(key)) => replay(kind, &key, *existing).map(Some),
        (Insertion::InFlight, Some(key)) => Err(QueueError::KeyInFlight { key: key.key }),
        (_, None) => Err(QueueError::Store(StoreError::Corrupt(
            "a job without an idempotency key was refused as a duplicate".to_owned(),
        ))),
    }
}

/// Submission, cancellation, deletion and live updates of jobs.
pub trait JobService: Send + Sync + std::fmt::Debug + 'static {
    /// Where the jobs are kept (listings, records, results, figures, readiness).
    fn store(&self) -> &Arc<dyn JobStore>;
    /// Stores a new job and queues it; with an idempotency key held by an earlier job of the
    /// same submission, gives that job instead (whatever its status, even with a full queue).
    ///
    /// # Errors
    /// [`QueueError::Full`] when the queue limit is reached, [`QueueError::KeyReused`] when
    /// the key is held by a job of another submission, [`QueueError::KeyInFlight`] while
    /// the job holding it is being stored.
    fn submit(&self, submission: Submission) -> BoxFuture<'_, Result<JobRecord, QueueError>>;
    /// Cancels a queued job at once, or asks a running one to stop.
    fn cancel(&self, id: Uuid) -> BoxFuture<'_, Result<JobRecord, QueueError>>;
    /// Deletes a finished job and everything stored with it.
    fn delete(&self, id: Uuid) -> BoxFuture<'_, Result<(), QueueError>>;
    /// Live updates of `current` while it is unfinished; `None` once it is finished.
    fn subscribe(&self, current: &JobRecord) -> Option<watch::Receiver<JobRecord>>;
    /// Run times of the jobs this process finished.
    fn timings(&self) -> &JobTimings;
    /// Jobs by status, for metrics.
    fn counts_by_status(&self) -> BoxFuture<'_, Vec<(&'static str, usize)>>;
    /// Stops taking work and waits for the workers; interrupted work runs again later.
    fn shutdown(&self) -> BoxFuture<'_, ()>;
}
