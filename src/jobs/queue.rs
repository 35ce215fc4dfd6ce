//! The job queue: a bounded wait list, a fixed number of workers running CPU-bound jobs on
//! tokio's blocking pool, cancellation, live progress, and recovery after a restart.
//!
//! A worker takes the oldest waiting job, marks it running, runs [`JobKind::run`] on a
//! blocking thread and stores its output. Progress is sampled by a ticker every
//! [`TICK`] and published to subscribers (server-sent events); the store gets it every
//! [`PERSIST_EVERY`] ticks. On shutdown running jobs are told to stop and are left
//! `running` in the store; [`JobQueue::start`] re-queues every unfinished job, which is safe
//! because jobs are deterministic.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use time::OffsetDateTime;
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;
use uuid::Uuid;

use futures::FutureExt;
use futures::future::BoxFuture;
use tracing::Instrument;

use super::progress::SharedProgress;
use super::queue_core::{QueueCore, job_span, note_request};
use super::service::{replay, settle};
use super::store::{JobStore, StoreError};
use super::{
    JobFailure, JobKind, JobOutput, JobRecord, JobService, JobStatus, Progress, QueueError,
    Submission,
};

/// How often a running job's progress is sampled.
pub const TICK: Duration = Duration::from_millis(100);
/// Progress is written to the store every this many ticks (once a second).
pub const PERSIST_EVERY: u32 = 10;
/// How long a cancellation waits for a worker that has just taken the job to store it as
/// running (or cancelled); after that it answers from the store.
const START_WAIT: Duration = Duration::from_secs(5);
/// `Retry-After` of a full queue, seconds.
pub const RETRY_AFTER_S: u64 = 5;
/// `Retry-After` of a full store, seconds; a job whose outcome could not be stored for
/// want of space is run again after this long.
pub const STORAGE_RETRY_S: u64 = 10;

/// A job that is waiting or running in this process.
#[derive(Debug)]
struct Live {
    cancel: Arc<AtomicBool>,
    updates: watch::Sender<JobRecord>,
}

#[derive(Debug, Default)]
struct State {
    waiting: VecDeque<Uuid>,
    /// Submissions that passed the limit check and are being written to the store.
    reserved: usize,
    live: HashMap<Uuid, Live>,
}

/// The queue and its workers.
pub struct JobQueue {
    core: QueueCore,
    max_queued: usize,
    state: Mutex<State>,
}

impl std::fmt::Debug for JobQueue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobQueue")
            .field("kinds", &self.core.kind_names())
            .field("max_queued", &self.max_queued)
            .finish_non_exhaustive()
    }
}

impl JobQueue {
    /// Re-queues every unfinished job of `store` and starts `workers` workers (0: jobs are
    /// accepted and stored but not run here). A full store does not keep it from starting.
    pub async fn start(
        store: Arc<dyn JobStore>,
        kinds: Vec<Arc<dyn JobKind>>,
        workers: usize,
        max_queued: usize,
    ) -> Result<Arc<Self>, StoreError> {
        let queue = Arc::new(Self {
            core: QueueCore::new(store, kinds),
            max_queued,
            state: Mutex::new(State::default()),
        });
        for mut record in queue.store().unfinished().await? {
            if record.status == JobStatus::Running {
                tracing::info!(id = %record.id, kind = %record.kind, "re-queueing a job interrupted by a restart");
            }
            record.status = JobStatus::Queued;
            record.progress = Progress::default();
            record.started_at = None;
            match queue.store().update(record.clone()).await {
                Ok(()) => {}
                // Unfinished either way: it is queued here and stored once there is room.
                Err(StoreError::Full(error)) => {
                    tracing::warn!(id = %record.id, %error, "job store full: re-queueing a job without storing it");
                }
                Err(error) => return Err(error),
            }
            let mut state = queue.lock();
            state.waiting.push_back(record.id);
            state.live.insert(record.id, Live::new(record));
        }
        queue
            .core
            .start_workers(workers, || Arc::clone(&queue).work());
        Ok(queue)
    }

    pub fn store(&self) -> &Arc<dyn JobStore> {
        self.core.store()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stores a new job and queues it, or gives the job holding its idempotency key (see
    /// [`JobService::submit`]).
    ///
    /// # Errors
    /// [`QueueError::Full`] when `max_queued` jobs are waiting, [`QueueError::KeyReused`]
    /// and [`QueueError::KeyInFlight`].
    pub async fn submit(&self, submission: Submission) -> Result<JobRecord, QueueError> {
        self.core.kind(&submission.kind)?;
        let key = submission.idempotency.clone();
        if let Some(key) = &key {
            // A repeated submission is answered even when the queue is full.
            if let Some(existing) = self.store().by_idempotency_key(key.key.clone()).await? {
                return replay(&submission.kind, key, existing);
            }
        }
        {
            let mut state = self.lock();
            let queued = state.waiting.len() + state.reserved;
            if queued >= self.max_queued {
                return Err(QueueError::Full { queued });
            }
            state.reserved += 1;
        }
        let record = submission.record();
        let stored = self.store().insert(record.clone(), submission.input).await;
        let mut state = self.lock();
        state.reserved -= 1;
        if let Some(earlier) = settle(&submission.kind, key, stored?)? {
            return Ok(earlier);
        }
        state.waiting.push_back(record.id);
        state.live.insert(record.id, Live::new(record.clone()));
        drop(state);
        self.core.wake_one();
        Ok(record)
    }

    /// Cancels a queued job at once, or asks a running one to stop.
    ///
    /// A job a worker has just taken but not yet stored as running is answered once the
    /// worker has decided (it checks the cancellation first): `cancelled` if it had not
    /// started, else `running`; so no read after the answer shows it `queued`.
    pub async fn cancel(&self, id: Uuid) -> Result<JobRecord, QueueError> {
        let (was_waiting, taken) = {
            let mut state = self.lock();
            let position = state.waiting.iter().position(|w| *w == id);
            if let Some(position) = position {
                state.waiting.remove(position);
                (true, None)
            } else {
                let taken = state.live.get(&id).map(|live| {
                    live.cancel.store(true, Ordering::SeqCst);
                    live.updates.subscribe()
                });
                (false, taken)
            }
        };
        if was_waiting {
            let record = self
                .store()
                .get(id)
                .await?
                .ok_or(QueueError::NotFound(id))?;
            return Ok(self.finish(record, JobStatus::Cancelled).await?);
        }
        let decided = match taken {
            Some(mut updates) => {
                let started = updates.wait_for(|r| r.status != JobStatus::Queued);
                match tokio::time::timeout(START_WAIT, started).await {
                    Ok(Ok(record)) => Some(record.clone()),
                    _ => None,
                }
            }
            None => None,
        };
        let from_worker = decided.is_some();
        let record = match decided {
            Some(record) => record,
            None => self
                .store()
                .get(id)
                .await?
                .ok_or(QueueError::NotFound(id))?,
        };
        match record.status {
            // Stopped before it started, by this cancellation or an earlier one.
            JobStatus::Cancelled if from_worker => Ok(record),
            status if status.is_finished() => Err(QueueError::Finished { id, status }),
            _ => Ok(record),
        }
    }

    /// Deletes a finished job and its files.
    pub async fn delete(&self, id: Uuid) -> Result<(), QueueError> {
        self.core.delete(id).await
    }

    /// Live updates of `current` while it is waiting or running here; `None` once it is
    /// finished (or unknown).
    pub fn subscribe(&self, current: &JobRecord) -> Option<watch::Receiver<JobRecord>> {
        self.lock()
            .live
            .get(&current.id)
            .map(|live| live.updates.subscribe())
    }

    /// Stops taking jobs, tells running jobs to stop and waits for the workers; interrupted
    /// jobs stay `running` in the store and run again at the next start.
    pub async fn shutdown(&self) {
        self.core.shutdown().await;
    }

    /// Marks `record` finished now with `status`, stores it and sends it as the last live
    /// update.
    async fn finish(
        &self,
        mut record: JobRecord,
        status: JobStatus,
    ) -> Result<JobRecord, StoreError> {
        record.status = status;
        record.finished_at = Some(OffsetDateTime::now_utc());
        record.stage = None;
        self.store().update(record.clone()).await?;
        self.core.timings().record(&record);
        self.finish_live(&record);
        Ok(record)
    }

    fn finish_live(&self, record: &JobRecord) {
        if let Some(live) = self.lock().live.remove(&record.id) {
            live.updates.send_replace(record.clone());
        }
    }

    async fn work(self: Arc<Self>) {
        loop {
            let notified = self.core.woken();
            if self.core.is_shutting_down() {
                return;
            }
            let next = self.lock().waiting.pop_front();
            match next {
                Some(id) => match self.run(id).instrument(job_span(id)).await {
                    Ok(()) => {}
                    Err(QueueError::Store(StoreError::Full(error))) => {
                        tracing::warn!(%id, %error, "job store full: the job runs again later");
                        Arc::clone(&self).retry_later(id);
                    }
                    Err(error) => tracing::error!(%id, %error, "running a job"),
                },
                None => notified.await,
            }
        }
    }

    /// Queues `id` again after [`STORAGE_RETRY_S`]: its outcome could not be stored, and it
    /// stays unfinished in the store (a restart runs it again too).
    fn retry_later(self: Arc<Self>, id: Uuid) {
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_secs(STORAGE_RETRY_S)).await;
            if self.core.is_shutting_down() {
                return;
            }
            let mut state = self.lock();
            if state.live.contains_key(&id) && !state.waiting.contains(&id) {
                state.waiting.push_back(id);
                drop(state);
                self.core.wake_one();
            }
        });
    }

    async fn run(&self, id: Uuid) -> Result<(), QueueError> {
        let Some(mut record) = self.store().get(id).await? else {
            return Err(QueueError::NotFound(id));
        };
        note_request(&record);
        let kind = match self.core.kind_of(&record) {
            Ok(kind) => kind,
            Err(reason) => {
                record.error = Some(reason);
                self.finish(record, JobStatus::Failed).await?;
                return Ok(());
            }
        };
        let (cancel, updates) = {
            let state = self.lock();
            let live = state.live.get(&id).ok_or(QueueError::NotFound(id))?;
            (Arc::clone(&live.cancel), live.updates.clone())
        };
        if cancel.load(Ordering::SeqCst) {
            // Cancelled while this worker was taking it: it never starts.
            self.finish(record, JobStatus::Cancelled).await?;
            tracing::info!(%id, "job cancelled before it started");
            return Ok(());
        }
        record.status = JobStatus::Running;
        record.started_at = Some(OffsetDateTime::now_utc());
        record.attempts += 1;
        self.store().update(record.clone()).await?;
        updates.send_replace(record.clone());
        tracing::info!(%id, kind = %record.kind, attempt = record.attempts, "job started");

        let input = self.store().input(id).await?;
        let progress = self.core.progress(&cancel);
        let (stop_ticker, ticker) =
            self.spawn_ticker(record.clone(), Arc::clone(&progress), updates);
        let worker_progress = Arc::clone(&progress);
        let outcome =
            tokio::task::spawn_blocking(move || kind.run(&input, &*worker_progress)).await;
        // Stopped and awaited, not aborted: a progress write under way must not land after
        // the final record.
        let _ = stop_ticker.send(());
        let _ = ticker.await;

        record.progress = progress.snapshot();
        record.stage = progress.stage().map(str::to_owned);
        let cancelled = cancel.load(Ordering::SeqCst);
        let status = match outcome {
            Ok(Ok(_)) | Ok(Err(JobFailure::Cancelled)) if cancelled => JobStatus::Cancelled,
            Ok(Ok(output)) => match self.store_output(id, output).await {
                Ok(figures) => {
                    record.figures = figures;
                    record.progress.done = record.progress.total.max(record.progress.done);
                    JobStatus::Succeeded
                }
                Err(error) => {
                    tracing::error!(%id, %error, "storing a job's result");
                    record.error = Some(match error {
                        StoreError::Full(_) => {
                            "the result could not be stored: the job store is full".to_owned()
                        }
                        _ => "the result could not be stored".to_owned(),
                    });
                    JobStatus::Failed
                }
            },
            Ok(Err(JobFailure::Cancelled)) => {
                // Stopped by a shutdown: leave it `running` so the next start re-runs it.
                tracing::info!(%id, "job interrupted by shutdown");
                return Ok(());
            }
            Ok(Err(JobFailure::Failed(reason))) => {
                record.error = Some(reason);
                JobStatus::Failed
            }
            Err(panic) => {
                tracing::error!(%id, error = %panic, "job panicked");
                record.error = Some("internal error while running the job".to_owned());
                JobStatus::Failed
            }
        };
        let record = self.finish(record, status).await?;
        tracing::info!(%id, status = %record.status, "job finished");
        Ok(())
    }

    async fn store_output(&self, id: Uuid, output: JobOutput) -> Result<Vec<String>, StoreError> {
        let names = output.figures.iter().map(|f| f.name.clone()).collect();
        self.store()
            .put_result(id, output.result, output.figures)
            .await?;
        Ok(names)
    }

    /// Samples and publishes progress until the returned sender fires (or is dropped).
    fn spawn_ticker(
        &self,
        mut record: JobRecord,
        progress: Arc<SharedProgress>,
        updates: watch::Sender<JobRecord>,
    ) -> (oneshot::Sender<()>, JoinHandle<()>) {
        let store = Arc::clone(self.store());
        let (stop, mut stopped) = oneshot::channel::<()>();
        let handle = tokio::spawn(async move {
            let mut interval = tokio::time::interval(TICK);
            let mut ticks = 0u32;
            loop {
                tokio::select! {
                    _ = interval.tick() => {}
                    _ = &mut stopped => return,
                }
                ticks += 1;
                let now = progress.snapshot();
                let stage = progress.stage();
                if now == record.progress && stage == record.stage.as_deref() {
                    continue;
                }
                record.progress = now;
                record.stage = stage.map(str::to_owned);
                updates.send_replace(record.clone());
                if ticks >= PERSIST_EVERY {
                    ticks = 0;
                    if let Err(error) = store.update(record.clone()).await {
                        tracing::warn!(id = %record.id, %error, "persisting progress");
                    }
                }
            }
        });
        (stop, handle)
    }
}

impl Live {
    fn new(record: JobRecord) -> Self {
        Self {
            cancel: Arc::new(AtomicBool::new(false)),
            updates: watch::Sender::new(record),
        }
    }
}

impl JobService for JobQueue {
    fn store(&self) -> &Arc<dyn JobStore> {
        JobQueue::store(self)
    }

    fn submit(&self, submission: Submission) -> BoxFuture<'_, Result<JobRecord, QueueError>> {
        JobQueue::submit(self, submission).boxed()
    }

    fn cancel(&self, id: Uuid) -> BoxFuture<'_, Result<JobRecord, QueueError>> {
        JobQueue::cancel(self, id).boxed()
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, Result<(), QueueError>> {
        JobQueue::delete(self, id).boxed()
    }

    fn subscribe(&self, current: &JobRecord) -> Option<watch::Receiver<JobRecord>> {
        JobQueue::subscribe(self, current)
    }

    fn timings(&self) -> &crate::jobs::JobTimings {
        self.core.timings()
    }

    fn counts_by_status(&self) -> BoxFuture<'_, Vec<(&'static str, usize)>> {
        self.core.counts_by_status().boxed()
    }

    fn shutdown(&self) -> BoxFuture<'_, ()> {
        JobQueue::shutdown(self).boxed()
    }
}

#[cfg(test)]
#[path = "queue_tests.rs"]
mod tests;
