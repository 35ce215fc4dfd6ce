//! The queue shared by replicas on PostgreSQL: every replica's workers claim queued jobs,
//! shards of sharded jobs and finished-shard assemblies from the database (see
//! [`super::pg_claims`]), hold them by a lease they renew, and store the outcome.
//!
//! Nothing about a job lives only in one process: submission counts the queued jobs in the
//! database (the 429 limit is global), cancellation is a column every runner reads at its
//! next renewal (at once on the replica that received it), and live updates for the events
//! stream are read back from the database, so any replica follows any job. Work is found by
//! polling every [`POLL`] (and at once after a local submission): see `docs/scale-out.md`
//! for why polling rather than `LISTEN/NOTIFY`.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures::FutureExt;
use futures::future::BoxFuture;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::Instrument;
use uuid::Uuid;

use super::pg_claims::{self, Claim, Ending, Lease, ShardDone};
use super::progress::SharedProgress;
use super::queue_core::{QueueCore, job_span, note_request};
use super::service::{replay, settle};
use super::{
    Document, JobFailure, JobKind, JobOutput, JobRecord, JobService, JobStore, PgStore, Progress,
    QueueError, StoreError, Submission,
};

/// How often an idle worker looks for work, and an events stream re-reads its job.
pub const POLL: Duration = Duration::from_millis(250);
/// How often a running job's lease is renewed and its progress stored (at most).
const RENEW_EVERY: Duration = Duration::from_secs(1);
/// Pause after the database failed to answer a worker.
const BACKOFF: Duration = Duration::from_secs(1);
/// The stage of a sharded job while its shards' outputs are put together.
const ASSEMBLING: &str = "assembling";

/// Settings of a [`SharedQueue`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SharedQueueConfig {
    /// Jobs or shards run at once by this replica (0: an API-only replica).
    pub workers: usize,
    /// Queued jobs (over every replica) before submissions are refused.
    pub max_queued: usize,
    /// How long claimed work stays this replica's without a renewal: a replica that died
    /// loses its work to the others after this long.
    pub lease: Duration,
}

/// The queue on PostgreSQL.
pub struct SharedQueue {
    core: QueueCore,
    pg: PgStore,
    config: SharedQueueConfig,
    /// Cancel flags of the jobs running here, for cancellations received here.
    running: Mutex<HashMap<Uuid, Vec<Arc<AtomicBool>>>>,
}

impl std::fmt::Debug for SharedQueue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SharedQueue")
            .field("kinds", &self.core.kind_names())
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

/// What a claimed piece of work is, for renewals and release.
#[derive(Debug, Clone, Copy)]
enum Held {
    Job {
        id: Uuid,
    },
    Shard {
        id: Uuid,
        index: i32,
    },
    /// A sharded job's assembly (its progress is complete already).
    Assembly {
        id: Uuid,
    },
}

impl SharedQueue {
    /// Starts `config.workers` workers on `pg`.
    pub fn start(
        pg: PgStore,
        kinds: Vec<Arc<dyn JobKind>>,
        config: SharedQueueConfig,
    ) -> Arc<Self> {
        let queue = Arc::new(Self {
            core: QueueCore::new(Arc::new(pg.clone()), kinds),
            pg,
            config,
            running: Mutex::new(HashMap::new()),
        });
        queue
            .core
            .start_workers(config.workers, || Arc::clone(&queue).work());
        queue
    }

    pub fn store(&self) -> &Arc<dyn JobStore> {
        self.core.store()
    }

    fn running(&self) -> std::sync::MutexGuard<'_, HashMap<Uuid, Vec<Arc<AtomicBool>>>> {
        self.running.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stores a new job, and its shards when the kind has them, or gives the job holding its
    /// idempotency key (see [`JobService::submit`]).
    ///
    /// # Errors
    /// [`QueueError::Full`] when `max_queued` jobs are queued over every replica,
    /// [`QueueError::KeyReused`] and [`QueueError::KeyInFlight`].
    pub async fn submit(&self, submission: Submission) -> Result<JobRecord, QueueError> {
        let kind = submission.kind.clone();
        let job_kind = Arc::clone(self.core.kind(&kind)?);
        let key = submission.idempotency.clone();
        if let Some(key) = &key {
            // A repeated submission is answered without planning the job again.
            if let Some(existing) = self.store().by_idempotency_key(key.key.clone()).await? {
                return replay(&kind, key, existing);
            }
        }
        let mut record = submission.record();
        let input = submission.input;
        // Planning validates the input (and may read what it names): off the runtime. A kind
        // that cannot plan this input runs it whole (and reports the error there).
        let (plan, input) = tokio::task::spawn_blocking(move || {
            let plan = job_kind.sharded().map(|s| s.plan(&input));
            (plan, input)
        })
        .await
        .map_err(|e| QueueError::Store(StoreError::Io(format!("planning a job: {e}"))))?;
        let plan = plan.and_then(|plan| match plan {
            Ok(plan) => Some(plan),
            Err(error) => {
                tracing::warn!(kind = %kind, %error, "cannot shard a job, it runs whole");
                None
            }
        });
        record.progress.total = plan.as_ref().map_or(0, |p| p.total);
        let inserted = pg_claims::submit(
            self.pg.pool(),
            &record,
            &input,
            plan,
            self.config.max_queued,
        )
        .await?;
        if let Some(earlier) = settle(&kind, key, inserted)? {
            return Ok(earlier);
        }
        self.core.wake_one();
        Ok(record)
    }

    /// Cancels a queued job at once, or asks its runners (on any replica) to stop.
    pub async fn cancel(&self, id: Uuid) -> Result<JobRecord, QueueError> {
        if let Some(flags) = self.running().get(&id) {
            for flag in flags {
                flag.store(true, Ordering::SeqCst);
            }
        }
        if let Some(record) = pg_claims::cancel(self.pg.pool(), id).await? {
            self.core.timings().record(&record);
            return Ok(record);
        }
        let record = self
            .store()
            .get(id)
            .await?
            .ok_or(QueueError::NotFound(id))?;
        Err(QueueError::Finished {
            id,
            status: record.status,
        })
    }

    /// Deletes a finished job and everything stored with it.
    pub async fn delete(&self, id: Uuid) -> Result<(), QueueError> {
        self.core.delete(id).await
    }

    /// Live updates of `current`, read back from the database, while it is unfinished;
    /// `None` once it is finished.
    pub fn subscribe(&self, current: &JobRecord) -> Option<watch::Receiver<JobRecord>> {
        (!current.status.is_finished()).then(|| self.follow(current.clone()))
    }

    /// Stops claiming work and waits for the workers; the work they held is released for
    /// the other replicas.
    pub async fn shutdown(&self) {
        self.core.shutdown().await;
    }

    async fn work(self: Arc<Self>) {
        while !self.core.is_shutting_down() {
            let notified = self.core.woken();
            let token = Uuid::new_v4();
            match pg_claims::claim(self.pg.pool(), token, self.config.lease).await {
                Ok(Some(claim)) => {
                    let span = job_span(claim.record().id);
                    span.in_scope(|| note_request(claim.record()));
                    if let Err(error) = self.execute(claim, token).instrument(span).await {
                        tracing::error!(%error, "running claimed work");
                        tokio::time::sleep(BACKOFF).await;
                    }
                }
                Ok(None) => {
                    let _ = tokio::time::timeout(POLL, notified).await;
                }
                Err(error) => {
                    tracing::warn!(%error, "claiming work");
                    tokio::time::sleep(BACKOFF).await;
                }
            }
        }
    }

    async fn execute(&self, claim: Claim, token: Uuid) -> Result<(), StoreError> {
        match claim {
            Claim::Job {
                record,
                cancel_requested: true,
                ..
            } => {
                let ending = Ending::Cancelled {
                    progress: record.progress,
                };
                pg_claims::finish(self.pg.pool(), record.id, token, ending).await?;
                Ok(())
            }
            Claim::Job { record, input, .. } => self.run_whole(record, input, token).await,
            Claim::Shard {
                record,
                input,
                index,
                key,
            } => self.run_shard(record, input, index, key, token).await,
            Claim::Assembly { record, input } => self.assemble(record, input, token).await,
        }
    }

    /// Runs `work` on a blocking thread while renewing the lease of `held`; `None` when the
    /// lease was lost (or the process shuts down) and the outcome must not be stored.
    async fn hold<T: Send + 'static>(
        &self,
        held: Held,
        token: Uuid,
        work: impl FnOnce(&SharedProgress) -> T + Send + 'static,
    ) -> (Option<T>, Progress) {
        let id = match held {
            Held::Job { id } | Held::Shard { id, .. } | Held::Assembly { id } => id,
        };
        let cancel = Arc::new(AtomicBool::new(false));
        self.running()
            .entry(id)
            .or_default()
            .push(Arc::clone(&cancel));
        let progress = self.core.progress(&cancel);
        let lost = Arc::new(AtomicBool::new(false));
        let keeper = self.spawn_keeper(
            held,
            token,
            Arc::clone(&progress),
            Arc::clone(&lost),
            cancel.clone(),
        );
        let worker_progress = Arc::clone(&progress);
        let outcome = tokio::task::spawn_blocking(move || work(&worker_progress)).await;
        keeper.abort();
        if let Some(flags) = self.running().get_mut(&id) {
            flags.retain(|f| !Arc::ptr_eq(f, &cancel));
        }
        self.running().retain(|_, flags| !flags.is_empty());
        let done = progress.snapshot();
        if lost.load(Ordering::SeqCst) {
            tracing::warn!(%id, "lease lost: another worker runs this, the outcome is dropped");
            return (None, done);
        }
        if self.core.is_shutting_down() && !cancel.load(Ordering::SeqCst) {
            let shard = match held {
                Held::Job { .. } | Held::Assembly { .. } => None,
                Held::Shard { index, .. } => Some(index),
            };
            if let Err(error) = pg_claims::release(self.pg.pool(), id, shard, token).await {
                tracing::warn!(%id, %error, "releasing a lease at shutdown");
            }
            tracing::info!(%id, "interrupted by shutdown, released for another worker");
            return (None, done);
        }
        match outcome {
            Ok(value) => (Some(value), done),
            Err(panic) => {
                tracing::error!(%id, error = %panic, "job panicked");
                (None, done)
            }
        }
    }

    fn spawn_keeper(
        &self,
        held: Held,
        token: Uuid,
        progress: Arc<SharedProgress>,
        lost: Arc<AtomicBool>,
        cancel: Arc<AtomicBool>,
    ) -> JoinHandle<()> {
        let pool = self.pg.pool().clone();
        let lease = self.config.lease;
        let every = RENEW_EVERY.min(lease / 3);
        tokio::spawn(async move {
            let mut interval = tokio::time::interval(every);
            interval.tick().await;
            loop {
                interval.tick().await;
                let now = progress.snapshot();
                let stage = progress.stage();
                let renewed = match held {
                    Held::Job { id } => {
                        pg_claims::renew_job(&pool, id, token, lease, Some(now), stage).await
                    }
                    Held::Assembly { id } => {
                        pg_claims::renew_job(&pool, id, token, lease, None, Some(ASSEMBLING)).await
                    }
                    Held::Shard { id, index } => {
                        pg_claims::renew_shard(&pool, id, index, token, lease, now.done, stage)
                            .await
                    }
                };
                match renewed {
                    Ok(Lease::Held) => {}
                    Ok(Lease::Stop) => cancel.store(true, Ordering::SeqCst),
                    Ok(Lease::Lost) => {
                        lost.store(true, Ordering::SeqCst);
                        cancel.store(true, Ordering::SeqCst);
                        return;
                    }
                    // The database is away: keep working, the lease is renewed when it is
                    // back (or found lost).
                    Err(error) => tracing::warn!(%error, "renewing a lease"),
                }
            }
        })
    }

    async fn run_whole(
        &self,
        record: JobRecord,
        input: Document,
        token: Uuid,
    ) -> Result<(), StoreError> {
        let id = record.id;
        tracing::info!(%id, kind = %record.kind, attempt = record.attempts, "job started");
        let ending = match self.core.kind_of(&record) {
            Err(reason) => Ending::Failed(reason),
            Ok(kind) => {
                let (outcome, done) = self
                    .hold(Held::Job { id }, token, move |progress| {
                        kind.run(&input, progress)
                    })
                    .await;
                match outcome {
                    None => return Ok(()),
                    Some(outcome) => ending(outcome, done),
                }
            }
        };
        self.finish(id, token, ending).await
    }

    async fn run_shard(
        &self,
        record: JobRecord,
        input: Document,
        index: i32,
        key: serde_json::Value,
        token: Uuid,
    ) -> Result<(), StoreError> {
        let id = record.id;
        let kind = match self.core.kind_of(&record) {
            Ok(kind) if kind.sharded().is_some() => kind,
            Ok(_) => {
                return pg_claims::fail_sharded(self.pg.pool(), id, "the job kind has no shards")
                    .await;
            }
            Err(reason) => return pg_claims::fail_sharded(self.pg.pool(), id, &reason).await,
        };
        tracing::debug!(%id, index, "shard started");
        let (outcome, done) = self
            .hold(Held::Shard { id, index }, token, move |progress| {
                let sharded = kind
                    .sharded()
                    .ok_or_else(|| JobFailure::Failed("not sharded".into()))?;
                let output = sharded.run_shard(&input, &key, progress)?;
                Ok((output, progress.stage()))
            })
            .await;
        match outcome {
            None | Some(Err(JobFailure::Cancelled)) => Ok(()),
            Some(Err(JobFailure::Failed(reason))) => {
                pg_claims::fail_sharded(self.pg.pool(), id, &reason).await
            }
            Some(Ok((output, stage))) => {
                let stored = pg_claims::finish_shard(
                    self.pg.pool(),
                    id,
                    index,
                    token,
                    self.config.lease,
                    output,
                    done.done,
                    stage,
                )
                .await?;
                if stored == ShardDone::Last {
                    let (record, input) =
                        (self.store().get(id).await?, self.store().input(id).await?);
                    if let Some(record) = record {
                        return self.assemble(record, input, token).await;
                    }
                }
                Ok(())
            }
        }
    }

    async fn assemble(
        &self,
        record: JobRecord,
        input: Document,
        token: Uuid,
    ) -> Result<(), StoreError> {
        let id = record.id;
        let total = record.progress.total;
        let kind = match self.core.kind_of(&record) {
            Ok(kind) => kind,
            Err(reason) => return self.finish(id, token, Ending::Failed(reason)).await,
        };
        let outputs = pg_claims::shard_outputs(self.pg.pool(), id).await?;
        tracing::info!(%id, shards = outputs.len(), "assembling a sharded job");
        let (outcome, _) = self
            .hold(Held::Assembly { id }, token, move |_| {
                let sharded = kind
                    .sharded()
                    .ok_or_else(|| JobFailure::Failed("not sharded".into()))?;
                sharded.assemble(&input, outputs)
            })
            .await;
        let Some(outcome) = outcome else {
            return Ok(());
        };
        let ending = ending(outcome, Progress { done: total, total });
        self.finish(id, token, ending).await
    }

    async fn finish(&self, id: Uuid, token: Uuid, ending: Ending) -> Result<(), StoreError> {
        match pg_claims::finish(self.pg.pool(), id, token, ending).await? {
            Some(record) => {
                self.core.timings().record(&record);
                tracing::info!(%id, status = %record.status, "job finished");
            }
            None => tracing::warn!(%id, "lease lost before the outcome was stored"),
        }
        Ok(())
    }

    /// Polls the database for a job's changes until it is finished or nobody listens.
    fn follow(&self, current: JobRecord) -> watch::Receiver<JobRecord> {
        let (sender, receiver) = watch::channel(current);
        let store = Arc::clone(self.store());
        tokio::spawn(async move {
            loop {
                tokio::select! {
                    () = sender.closed() => return,
                    () = tokio::time::sleep(POLL) => {}
                }
                let id = sender.borrow().id;
                match store.get(id).await {
                    Ok(Some(record)) => {
                        let finished = record.status.is_finished();
                        sender.send_if_modified(|last| {
                            let changed = *last != record;
                            *last = record;
                            changed
                        });
                        if finished {
                            return;
                        }
                    }
                    Ok(None) => return,
                    Err(error) => tracing::warn!(%id, %error, "following a job"),
                }
            }
        });
        receiver
    }
}

/// The ending of a run.
fn ending(outcome: Result<JobOutput, JobFailure>, progress: Progress) -> Ending {
    match outcome {
        Ok(output) => Ending::Succeeded {
            result: output.result,
            figures: output.figures,
            progress,
        },
        Err(JobFailure::Cancelled) => Ending::Cancelled { progress },
        Err(JobFailure::Failed(reason)) => Ending::Failed(reason),
    }
}

impl JobService for SharedQueue {
    fn store(&self) -> &Arc<dyn JobStore> {
        SharedQueue::store(self)
    }

    fn submit(&self, submission: Submission) -> BoxFuture<'_, Result<JobRecord, QueueError>> {
        SharedQueue::submit(self, submission).boxed()
    }

    fn cancel(&self, id: Uuid) -> BoxFuture<'_, Result<JobRecord, QueueError>> {
        SharedQueue::cancel(self, id).boxed()
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, Result<(), QueueError>> {
        SharedQueue::delete(self, id).boxed()
    }

    fn subscribe(&self, current: &JobRecord) -> Option<watch::Receiver<JobRecord>> {
        SharedQueue::subscribe(self, current)
    }

    fn timings(&self) -> &crate::jobs::JobTimings {
        self.core.timings()
    }

    fn counts_by_status(&self) -> BoxFuture<'_, Vec<(&'static str, usize)>> {
        self.core.counts_by_status().boxed()
    }

    fn shutdown(&self) -> BoxFuture<'_, ()> {
        SharedQueue::shutdown(self).boxed()
    }
}
