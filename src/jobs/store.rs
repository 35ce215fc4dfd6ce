//! The job store trait: everything the queue and the API keep about jobs.
//!
//! The file store ([`super::FileStore`]) implements it on a data directory; a shared
//! database can implement it so that several replicas serve the same jobs.

use std::collections::BTreeMap;
use std::time::Duration;

use futures::future::BoxFuture;
use time::OffsetDateTime;
use uuid::Uuid;

use super::{Document, Figure, Insertion, JobRecord, JobStatus, Notification};

/// A store operation failed (I/O, no space left, corrupt data, lost connection).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoreError {
    #[error("job store i/o: {0}")]
    Io(String),
    /// The device or the quota of the data directory (or the database's disk) is full:
    /// nothing was written, and the operation may succeed once space is freed.
    #[error("job store is full: {0}")]
    Full(String),
    /// The store cannot be reached (the database is down or refuses connections, no
    /// connection within the pool's acquire timeout); the operation may succeed later.
    #[error("job store is unavailable: {0}")]
    Unavailable(String),
    #[error("job store data is corrupt: {0}")]
    Corrupt(String),
    #[error("no job with id {0}")]
    NotFound(Uuid),
}

pub type StoreResult<T> = Result<T, StoreError>;

/// True for the I/O errors of a full device or quota (`ENOSPC`, `EDQUOT`).
pub fn is_storage_full(error: &std::io::Error) -> bool {
    use std::io::ErrorKind;
    /// `ENOSPC` and `EDQUOT` on Linux, for errors built from a raw code.
    const ENOSPC: i32 = 28;
    const EDQUOT: i32 = 122;
    matches!(
        error.kind(),
        ErrorKind::StorageFull | ErrorKind::QuotaExceeded
    ) || matches!(error.raw_os_error(), Some(ENOSPC | EDQUOT))
}

/// Which jobs to list, newest first (by creation time, then id).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct JobFilter {
    pub kind: Option<String>,
    pub status: Option<JobStatus>,
    /// Only jobs carrying every one of these labels with these values.
    pub labels: BTreeMap<String, String>,
    /// Only jobs after this one in the listing's order (its creation time and id): the
    /// keyset of the page before.
    pub after: Option<(OffsetDateTime, Uuid)>,
    pub offset: usize,
    pub limit: usize,
}

impl JobFilter {
    /// True when `record` is listed under this filter, on some page.
    pub fn matches(&self, record: &JobRecord) -> bool {
        self.kind.as_ref().is_none_or(|k| &record.kind == k)
            && self.status.is_none_or(|s| record.status == s)
            && self
                .labels
                .iter()
                .all(|(key, value)| record.labels.get(key) == Some(value))
    }

    /// True when `record` comes after the keyset [`JobFilter::after`] (always without one).
    pub fn is_after_keyset(&self, record: &JobRecord) -> bool {
        self.after
            .is_none_or(|after| (record.created_at, record.id) < after)
    }
}

/// One page of a listing and the number of jobs matching the filter (over every page,
/// whatever the keyset).
#[derive(Debug, Clone, PartialEq)]
pub struct JobPage {
    pub jobs: Vec<JobRecord>,
    pub total: usize,
}

/// Persistent job state. Every method is async so that a database can implement it.
pub trait JobStore: Send + Sync + std::fmt::Debug + 'static {
    /// Stores a new job and its input document. A job with an idempotency key is stored
    /// only when no other job holds that key live (one whose key expired gives it up).
    fn insert(&self, record: JobRecord, input: Document) -> BoxFuture<'_, StoreResult<Insertion>>;
    /// The job holding the live idempotency key `key`, if any.
    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// Replaces the job's record (status, progress, stage, timestamps, error, figures), all
    /// but its notification.
    fn update(&self, record: JobRecord) -> BoxFuture<'_, StoreResult<()>>;
    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    fn list(&self, filter: JobFilter) -> BoxFuture<'_, StoreResult<JobPage>>;
    /// Ids of the finished jobs that finished before `cutoff` (the retention sweep).
    fn finished_before(&self, cutoff: OffsetDateTime) -> BoxFuture<'_, StoreResult<Vec<Uuid>>>;
    /// Jobs that are queued or running, oldest first (re-run after a restart).
    fn unfinished(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>>;
    /// Number of jobs in each status.
    fn counts(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, usize)>>>;
    /// The input document, as inserted (an input stored as JSONB reads back as its compact
    /// JSON).
    fn input(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Document>>;
    /// Stores the result document and the figures of a job.
    fn put_result(
        &self,
        id: Uuid,
        result: Document,
        figures: Vec<Figure>,
    ) -> BoxFuture<'_, StoreResult<()>>;
    /// The stored result document, as written.
    fn result(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Document>>>;
    fn figure(&self, id: Uuid, name: String) -> BoxFuture<'_, StoreResult<Option<String>>>;
    /// Removes a job and everything stored with it; false when there was no such job.
    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>>;
    /// Up to `limit` ended jobs whose notification is pending and due at `now`, the longest
    /// due first; none of them is due again before `now + lease`, so that one deliverer (of
    /// any replica) tries each at a time.
    fn claim_due_notifications(
        &self,
        now: OffsetDateTime,
        lease: Duration,
        limit: usize,
    ) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>>;
    /// Replaces a job's notification (its state, attempts and next due time); the rest of
    /// the record is the queue's, and [`JobStore::update`] leaves the notification alone.
    fn set_notification(&self, id: Uuid, notify: Notification) -> BoxFuture<'_, StoreResult<()>>;
    /// Fails when the store cannot be written (readiness).
    fn check_writable(&self) -> BoxFuture<'_, StoreResult<()>>;
}
