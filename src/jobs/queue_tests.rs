//! The one-process queue's cancellation of a job that a worker is just taking, on a file
//! store whose reads and writes can be held back to open that window deterministically.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use futures::FutureExt;
use futures::future::BoxFuture;
use uuid::Uuid;

use super::JobQueue;
use crate::jobs::{
    Document, Figure, FileStore, Insertion, JobFailure, JobFilter, JobKind, JobOutput, JobPage,
    JobProgress, JobRecord, JobStatus, JobStore, StoreResult, Submission,
};

/// How long a held-back store call waits: far longer than the cancel takes to arrive.
const HOLD: Duration = Duration::from_millis(400);

/// A file store that holds back the next `get` or the next write of a `running` record.
#[derive(Debug)]
struct SlowStore {
    inner: FileStore,
    hold_next_get: AtomicBool,
    hold_running_write: AtomicBool,
}

impl JobStore for SlowStore {
    fn insert(&self, record: JobRecord, input: Document) -> BoxFuture<'_, StoreResult<Insertion>> {
        self.inner.insert(record, input)
    }
    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        self.inner.by_idempotency_key(key)
    }
    fn update(&self, record: JobRecord) -> BoxFuture<'_, StoreResult<()>> {
        async move {
            if record.status == JobStatus::Running
                && self.hold_running_write.swap(false, Ordering::SeqCst)
            {
                tokio::time::sleep(HOLD).await;
            }
            self.inner.update(record).await
        }
        .boxed()
    }
    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        async move {
            if self.hold_next_get.swap(false, Ordering::SeqCst) {
                tokio::time::sleep(HOLD).await;
            }
            self.inner.get(id).await
        }
        .boxed()
    }
    fn list(&self, filter: JobFilter) -> BoxFuture<'_, StoreResult<JobPage>> {
        self.inner.list(filter)
    }
    fn finished_before(
        &self,
        cutoff: time::OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        self.inner.finished_before(cutoff)
    }
    fn unfinished(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        self.inner.unfinished()
    }
    fn counts(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, usize)>>> {
        self.inner.counts()
    }
    fn input(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Document>> {
        self.inner.input(id)
    }
    fn put_result(
        &self,
        id: Uuid,
        result: Document,
        figures: Vec<Figure>,
    ) -> BoxFuture<'_, StoreResult<()>> {
        self.inner.put_result(id, result, figures)
    }
    fn result(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Document>>> {
        self.inner.result(id)
    }
    fn figure(&self, id: Uuid, name: String) -> BoxFuture<'_, StoreResult<Option<String>>> {
        self.inner.figure(id, name)
    }
    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        self.inner.delete(id)
    }
    fn claim_due_notifications(
        &self,
        now: time::OffsetDateTime,
        lease: std::time::Duration,
        limit: usize,
    ) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        self.inner.claim_due_notifications(now, lease, limit)
    }
    fn set_notification(
        &self,
        id: Uuid,
        notify: crate::jobs::Notification,
    ) -> BoxFuture<'_, StoreResult<()>> {
        self.inner.set_notification(id, notify)
    }
    fn check_writable(&self) -> BoxFuture<'_, StoreResult<()>> {
        self.inner.check_writable()
    }
}

/// Runs until cancelled.
struct UntilCancelled;

impl JobKind for UntilCancelled {
    fn name(&self) -> &'static str {
        "until-cancelled"
    }
    fn run(&self, _input: &Document, progress: &dyn JobProgress) -> Result<JobOutput, JobFailure> {
        while !progress.is_cancelled() {
            std::thread::sleep(Duration::from_millis(5));
        }
        Err(JobFailure::Cancelled)
    }
}

/// A queue with one worker on a [`SlowStore`] (in `dir`) and a job just submitted to it,
/// cancelled while the worker is held back in taking it.
async fn cancel_while_taken(
    dir: &tempfile::TempDir,
    hold: impl FnOnce(&SlowStore),
) -> (Arc<SlowStore>, JobRecord, JobRecord) {
    let store = Arc::new(SlowStore {
        inner: FileStore::open(dir.path()).unwrap(),
        hold_next_get: AtomicBool::new(false),
        hold_running_write: AtomicBool::new(false),
    });
    hold(&store);
    let shared: Arc<dyn JobStore> = store.clone();
    let queue = JobQueue::start(shared, vec![Arc::new(UntilCancelled)], 1, 8)
        .await
        .unwrap();
    let job = queue
        .submit(Submission::new(
            "until-cancelled",
            Document::json(b"{}".to_vec()),
        ))
        .await
        .unwrap();
    tokio::time::sleep(HOLD / 4).await;
    assert_eq!(
        queue.lock().waiting.len(),
        0,
        "the worker has taken the job"
    );
    let answer = queue.cancel(job.id).await.unwrap();
    let seen = store.inner.get(job.id).await.unwrap().unwrap();
    (store, answer, seen)
}

async fn finished(store: &SlowStore, id: Uuid) -> JobRecord {
    for _ in 0..200 {
        let record = store.inner.get(id).await.unwrap().unwrap();
        if record.status.is_finished() {
            return record;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("job {id} did not finish");
}

#[tokio::test]
async fn a_job_cancelled_before_its_worker_started_it_never_runs() {
    let dir = tempfile::tempdir().unwrap();
    // The worker's read of the job is held back: the cancel arrives before it starts.
    let (store, answer, seen) =
        cancel_while_taken(&dir, |s| s.hold_next_get.store(true, Ordering::SeqCst)).await;
    assert_eq!(answer.status, JobStatus::Cancelled, "{answer:?}");
    assert_eq!(seen.status, JobStatus::Cancelled, "{seen:?}");
    assert_eq!((seen.started_at, seen.attempts), (None, 0), "{seen:?}");
    assert!(seen.finished_at.is_some());
    assert_eq!(finished(&store, answer.id).await, seen);
}

#[tokio::test]
async fn a_job_cancelled_while_its_worker_marks_it_running_is_answered_running() {
    let dir = tempfile::tempdir().unwrap();
    // The worker's write of `running` is held back: the cancel waits for it.
    let (store, answer, seen) =
        cancel_while_taken(&dir, |s| s.hold_running_write.store(true, Ordering::SeqCst)).await;
    assert_eq!(answer.status, JobStatus::Running, "{answer:?}");
    assert_ne!(seen.status, JobStatus::Queued, "{seen:?}");
    assert_eq!(
        finished(&store, answer.id).await.status,
        JobStatus::Cancelled
    );
}
