//! The SQL of the shared queue: limited submission, claims with `FOR UPDATE SKIP LOCKED`,
//! leases, shard completion, cancellation.
//!
//! A claim writes a fresh lease token into the claimed row with an expiry; the claimer
//! renews it while it works and every later write checks the token, so work whose lease
//! expired and was claimed again by another worker is discarded, never stored twice. A
//! whole job is claimable when queued or when running with an expired lease; a shard
//! likewise; a sharded job whose shards are all done is claimable for assembly (the worker
//! finishing its last shard holds that lease already).

use std::time::Duration;

use sqlx::Row;
use sqlx::postgres::{PgPool, PgRow};
use uuid::Uuid;

use super::pg_store::{
    INPUT_COLUMNS, RECORD_COLUMNS, db, input_from_row, key_columns, key_holder, notify_columns,
    record_from_row, release_expired_key, to_i64, write_result,
};
use super::{
    Document, Figure, Insertion, JobRecord, JobStatus, Progress, QueueError, ShardPlan, StoreError,
    StoreResult,
};

/// Serialises submissions so that the queued-job count and the insert are atomic.
const SUBMIT_LOCK: i64 = 0x7472_696c_6162; // "trilab"

/// What a worker claimed.
#[derive(Debug)]
pub(crate) enum Claim {
    /// A whole (unsharded) job; `cancel_requested` when it was cancelled after its last
    /// runner died.
    Job {
        record: JobRecord,
        input: Document,
        cancel_requested: bool,
    },
    /// One shard of a sharded job.
    Shard {
        record: JobRecord,
        input: Document,
        index: i32,
        key: serde_json::Value,
    },
    /// A sharded job whose shards are all done.
    Assembly { record: JobRecord, input: Document },
}

impl Claim {
    /// The record of the claimed job.
    pub(crate) fn record(&self) -> &JobRecord {
        match self {
            Claim::Job { record, .. }
            | Claim::Shard { record, .. }
            | Claim::Assembly { record, .. } => record,
        }
    }
}

/// How a renewal went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Lease {
    Held,
    /// The job was cancelled (or, for a shard, its job ended): stop.
    Stop,
    /// Another worker holds it now: stop and store nothing.
    Lost,
}

/// How storing a shard's output went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ShardDone {
    /// Other shards remain.
    Stored,
    /// It was the last one: this worker holds the job's assembly lease.
    Last,
    /// The lease was lost or the job ended meanwhile: the output was dropped.
    Dropped,
}

fn secs(lease: Duration) -> f64 {
    lease.as_secs_f64()
}

fn with_input(row: &PgRow) -> StoreResult<(JobRecord, Document)> {
    Ok((record_from_row(row)?, input_from_row(row)?))
}

/// Inserts a job (and its shards) unless `max_queued` jobs are queued already, or gives the
/// job holding its live idempotency key (whatever the number of queued jobs).
pub(crate) async fn submit(
    pool: &PgPool,
    record: &JobRecord,
    input: &Document,
    plan: Option<ShardPlan>,
    max_queued: usize,
) -> Result<Insertion, QueueError> {
    let mut tx = pool.begin().await.map_err(db)?;
    sqlx::query("SELECT pg_advisory_xact_lock($1)")
        .bind(SUBMIT_LOCK)
        .execute(&mut *tx)
        .await
        .map_err(db)?;
    if let Some(key) = &record.idempotency {
        if let Some(holder) = key_holder(&mut *tx, &key.key).await? {
            return Ok(Insertion::Existing(Box::new(holder)));
        }
        release_expired_key(&mut tx, &key.key).await?;
    }
    let queued: i64 = sqlx::query_scalar("SELECT count(*) FROM jobs WHERE status = 'queued'")
        .fetch_one(&mut *tx)
        .await
        .map_err(db)?;
    let queued = usize::try_from(queued).unwrap_or(usize::MAX);
    if queued >= max_queued {
        return Err(QueueError::Full { queued });
    }
    let (key, fingerprint, expires_at) = key_columns(record);
    let (notify, notify_state, notify_due_at) =
        notify_columns(record.notify.as_ref(), record.created_at)?;
    let labels = serde_json::to_value(&record.labels)
        .map_err(|e| StoreError::Corrupt(format!("labels: {e}")))?;
    // Under the lock no other submission holds the key; an insert outside it (the store's
    // own) may, and then this one stores nothing.
    let inserted = sqlx::query(
        "INSERT INTO jobs (id, kind, status, progress_total, created_at, input_document, \
         input_type, sharded, idempotency_key, idempotency_fingerprint, idempotency_expires_at, \
         name, labels, request_id, notify, notify_state, notify_due_at) \
         VALUES ($1, $2, 'queued', $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, \
         $16) \
         ON CONFLICT (idempotency_key) DO NOTHING",
    )
    .bind(record.id)
    .bind(&record.kind)
    .bind(to_i64(plan.as_ref().map_or(0, |p| p.total)))
    .bind(record.created_at)
    .bind(&input.bytes)
    .bind(&input.media_type)
    .bind(plan.is_some())
    .bind(key)
    .bind(fingerprint)
    .bind(expires_at)
    .bind(&record.name)
    .bind(labels)
    .bind(&record.request_id)
    .bind(notify)
    .bind(notify_state)
    .bind(notify_due_at)
    .execute(&mut *tx)
    .await
    .map_err(db)?;
    if inserted.rows_affected() == 0 {
        return Ok(Insertion::InFlight);
    }
    if let Some(plan) = plan {
        sqlx::query(
            "INSERT INTO job_shards (job_id, index, key) \
             SELECT $1, (ordinality - 1)::integer, key FROM unnest($2::jsonb[]) WITH ORDINALITY AS k(key)",
        )
        .bind(record.id)
        .bind(plan.keys)
        .execute(&mut *tx)
        .await
        .map_err(db)?;
    }
    tx.commit().await.map_err(db)?;
    Ok(Insertion::Stored)
}

/// Claims the oldest claimable whole job, then an assembly, then a shard.
pub(crate) async fn claim(
    pool: &PgPool,
    token: Uuid,
    lease: Duration,
) -> StoreResult<Option<Claim>> {
    let job = sqlx::query(&format!(
        "UPDATE jobs SET status = 'running', started_at = now(), attempts = attempts + 1, \
         progress_done = 0, lease_owner = $1, lease_expires_at = now() + make_interval(secs => $2) \
         WHERE id = (SELECT id FROM jobs WHERE NOT sharded AND (status = 'queued' OR \
           (status = 'running' AND (lease_expires_at IS NULL OR lease_expires_at < now()))) \
           ORDER BY created_at, id LIMIT 1 FOR UPDATE SKIP LOCKED) \
         RETURNING {RECORD_COLUMNS}, {INPUT_COLUMNS}, cancel_requested"
    ))
    .bind(token)
    .bind(secs(lease))
    .fetch_optional(pool)
    .await
    .map_err(db)?;
    if let Some(row) = job {
        let (record, input) = with_input(&row)?;
        return Ok(Some(Claim::Job {
            record,
            input,
            cancel_requested: row.try_get("cancel_requested").map_err(db)?,
        }));
    }
    let assembly = sqlx::query(&format!(
        "UPDATE jobs SET lease_owner = $1, lease_expires_at = now() + make_interval(secs => $2) \
         WHERE id = (SELECT id FROM jobs j WHERE sharded AND status = 'running' \
           AND (lease_expires_at IS NULL OR lease_expires_at < now()) \
           AND NOT EXISTS (SELECT 1 FROM job_shards s WHERE s.job_id = j.id AND s.status <> 'done') \
           ORDER BY created_at, id LIMIT 1 FOR UPDATE SKIP LOCKED) \
         RETURNING {RECORD_COLUMNS}, {INPUT_COLUMNS}"
    ))
    .bind(token)
    .bind(secs(lease))
    .fetch_optional(pool)
    .await
    .map_err(db)?;
    if let Some(row) = assembly {
        let (record, input) = with_input(&row)?;
        return Ok(Some(Claim::Assembly { record, input }));
    }
    claim_shard(pool, token, lease).await
}

async fn claim_shard(pool: &PgPool, token: Uuid, lease: Duration) -> StoreResult<Option<Claim>> {
    let mut tx = pool.begin().await.map_err(db)?;
    let shard = sqlx::query(
        "WITH next AS (SELECT s.job_id, s.index FROM job_shards s JOIN jobs j ON j.id = s.job_id \
           WHERE j.status IN ('queued', 'running') AND NOT j.cancel_requested \
           AND (s.status = 'queued' OR (s.status = 'running' \
                AND (s.lease_expires_at IS NULL OR s.lease_expires_at < now()))) \
           ORDER BY j.created_at, j.id, s.index LIMIT 1 FOR UPDATE OF s SKIP LOCKED) \
         UPDATE job_shards s SET status = 'running', attempts = s.attempts + 1, \
           lease_owner = $1, lease_expires_at = now() + make_interval(secs => $2) \
         FROM next WHERE s.job_id = next.job_id AND s.index = next.index \
         RETURNING s.job_id, s.index, s.key",
    )
    .bind(token)
    .bind(secs(lease))
    .fetch_optional(&mut *tx)
    .await
    .map_err(db)?;
    let Some(shard) = shard else {
        return Ok(None);
    };
    let job_id: Uuid = shard.try_get("job_id").map_err(db)?;
    // Only a queued job's row is locked here (its first shard): shard completions lock the
    // job row before their shard row, and the opposite order would deadlock with them.
    sqlx::query(
        "UPDATE jobs SET status = 'running', started_at = now(), attempts = attempts + 1 \
         WHERE id = $1 AND status = 'queued'",
    )
    .bind(job_id)
    .execute(&mut *tx)
    .await
    .map_err(db)?;
    let row = sqlx::query(&format!(
        "SELECT {RECORD_COLUMNS}, {INPUT_COLUMNS} FROM jobs WHERE id = $1"
    ))
    .bind(job_id)
    .fetch_one(&mut *tx)
    .await
    .map_err(db)?;
    tx.commit().await.map_err(db)?;
    let (record, input) = with_input(&row)?;
    Ok(Some(Claim::Shard {
        record,
        input,
        index: shard.try_get("index").map_err(db)?,
        key: shard.try_get("key").map_err(db)?,
    }))
}

/// Renews a whole job's (or an assembly's) lease and stores its progress.
pub(crate) async fn renew_job(
    pool: &PgPool,
    id: Uuid,
    token: Uuid,
    lease: Duration,
    progress: Option<Progress>,
    stage: Option<&str>,
) -> StoreResult<Lease> {
    let cancel: Option<bool> = sqlx::query_scalar(
        "UPDATE jobs SET lease_expires_at = now() + make_interval(secs => $3), \
           progress_done = coalesce($4, progress_done), \
           progress_total = coalesce($5, progress_total), \
           progress_stage = coalesce($6, progress_stage) \
         WHERE id = $1 AND lease_owner = $2 AND status = 'running' RETURNING cancel_requested",
    )
    .bind(id)
    .bind(token)
    .bind(secs(lease))
    .bind(progress.map(|p| to_i64(p.done)))
    .bind(progress.map(|p| to_i64(p.total)))
    .bind(stage)
    .fetch_optional(pool)
    .await
    .map_err(db)?;
    Ok(match cancel {
        None => Lease::Lost,
        Some(true) => Lease::Stop,
        Some(false) => Lease::Held,
    })
}

/// Renews a shard's lease, stores its progress and the job's (the sum over its shards).
/// A shard run again keeps the progress of its earlier run until it passes it, so a job's
/// progress never goes back.
pub(crate) async fn renew_shard(
    pool: &PgPool,
    id: Uuid,
    index: i32,
    token: Uuid,
    lease: Duration,
    done: u64,
    stage: Option<&str>,
) -> StoreResult<Lease> {
    let live: Option<bool> = sqlx::query_scalar(
        "WITH shard AS (UPDATE job_shards SET lease_expires_at = now() + make_interval(secs => $4), \
           done = greatest(done, $5) \
           WHERE job_id = $1 AND index = $2 AND lease_owner = $3 AND status = 'running' \
           RETURNING job_id) \
         UPDATE jobs SET progress_done = (SELECT coalesce(sum(done), 0) FROM job_shards \
           WHERE job_id = $1 AND NOT (index = $2)) + greatest($5, (SELECT done FROM job_shards \
           WHERE job_id = $1 AND index = $2)), progress_stage = coalesce($6, progress_stage) \
         FROM shard WHERE jobs.id = shard.job_id AND jobs.status = 'running' \
         RETURNING NOT jobs.cancel_requested",
    )
    .bind(id)
    .bind(index)
    .bind(token)
    .bind(secs(lease))
    .bind(to_i64(done))
    .bind(stage)
    .fetch_optional(pool)
    .await
    .map_err(db)?;
    Ok(match live {
        // The shard was claimed again, or its job ended (cancelled, failed, deleted).
        None => Lease::Lost,
        Some(true) => Lease::Held,
        Some(false) => Lease::Stop,
    })
}

/// Gives a lease back (shutdown): the work is claimable again at once.
pub(crate) async fn release(
    pool: &PgPool,
    id: Uuid,
    shard: Option<i32>,
    token: Uuid,
) -> StoreResult<()> {
    let query = match shard {
        None => {
            "UPDATE jobs SET lease_owner = NULL, lease_expires_at = NULL \
                 WHERE id = $1 AND lease_owner = $3"
        }
        Some(_) => {
            "UPDATE job_shards SET lease_owner = NULL, lease_expires_at = NULL \
                    WHERE job_id = $1 AND index = $2 AND lease_owner = $3"
        }
    };
    sqlx::query(query)
        .bind(id)
        .bind(shard.unwrap_or(0))
        .bind(token)
        .execute(pool)
        .await
        .map_err(db)?;
    Ok(())
}

/// How a whole job or an assembly ended.
#[derive(Debug)]
pub(crate) enum Ending {
    Succeeded {
        result: Document,
        figures: Vec<Figure>,
        progress: Progress,
    },
    Failed(String),
    Cancelled {
        progress: Progress,
    },
}

/// Finishes a job held under `token`; a job cancelled meanwhile ends cancelled whatever
/// the outcome. Returns the final record, or `None` when the lease was lost.
pub(crate) async fn finish(
    pool: &PgPool,
    id: Uuid,
    token: Uuid,
    ending: Ending,
) -> StoreResult<Option<JobRecord>> {
    let mut tx = pool.begin().await.map_err(db)?;
    let held: Option<bool> = sqlx::query_scalar(
        "SELECT cancel_requested FROM jobs WHERE id = $1 AND lease_owner = $2 \
         AND status = 'running' FOR UPDATE",
    )
    .bind(id)
    .bind(token)
    .fetch_optional(&mut *tx)
    .await
    .map_err(db)?;
    let Some(cancel_requested) = held else {
        return Ok(None);
    };
    let (status, error, figures, progress) = match ending {
        Ending::Cancelled { progress } => (JobStatus::Cancelled, None, Vec::new(), Some(progress)),
        Ending::Succeeded { progress, .. } if cancel_requested => {
            (JobStatus::Cancelled, None, Vec::new(), Some(progress))
        }
        Ending::Succeeded {
            result,
            figures,
            progress,
        } => {
            write_result(&mut tx, id, result, &figures).await?;
            let names = figures.into_iter().map(|f| f.name).collect();
            let done = Progress {
                done: progress.total.max(progress.done),
                total: progress.total,
            };
            (JobStatus::Succeeded, None, names, Some(done))
        }
        Ending::Failed(reason) => (JobStatus::Failed, Some(reason), Vec::new(), None),
    };
    let row = sqlx::query(&format!(
        "UPDATE jobs SET status = $2, error = $3, figures = $4, \
           progress_done = coalesce($5, progress_done), \
           progress_total = coalesce($6, progress_total), finished_at = now(), \
           progress_stage = NULL, lease_owner = NULL, lease_expires_at = NULL \
         WHERE id = $1 RETURNING {RECORD_COLUMNS}"
    ))
    .bind(id)
    .bind(status.as_str())
    .bind(error)
    .bind(figures)
    .bind(progress.map(|p| to_i64(p.done)))
    .bind(progress.map(|p| to_i64(p.total)))
    .fetch_one(&mut *tx)
    .await
    .map_err(db)?;
    tx.commit().await.map_err(db)?;
    record_from_row(&row).map(Some)
}

/// Stores a shard's output and the stage it last named (the job's, when it named one);
/// the worker storing the last one takes the assembly lease.
#[allow(clippy::too_many_arguments)]
pub(crate) async fn finish_shard(
    pool: &PgPool,
    id: Uuid,
    index: i32,
    token: Uuid,
    lease: Duration,
    output: String,
    done: u64,
    stage: Option<&str>,
) -> StoreResult<ShardDone> {
    let mut tx = pool.begin().await.map_err(db)?;
    // The job row first: completions of one job's shards are serialised, so exactly one
    // of them sees no shard left.
    let running: Option<bool> = sqlx::query_scalar(
        "SELECT status = 'running' AND NOT cancel_requested FROM jobs WHERE id = $1 FOR UPDATE",
    )
    .bind(id)
    .fetch_optional(&mut *tx)
    .await
    .map_err(db)?;
    if running != Some(true) {
        return Ok(ShardDone::Dropped);
    }
    let stored = sqlx::query(
        "UPDATE job_shards SET status = 'done', output = $4, done = $5, lease_owner = NULL, \
           lease_expires_at = NULL \
         WHERE job_id = $1 AND index = $2 AND lease_owner = $3 AND status = 'running'",
    )
    .bind(id)
    .bind(index)
    .bind(token)
    .bind(output)
    .bind(to_i64(done))
    .execute(&mut *tx)
    .await
    .map_err(db)?;
    if stored.rows_affected() == 0 {
        return Ok(ShardDone::Dropped);
    }
    let remaining: i64 = sqlx::query_scalar(
        "UPDATE jobs SET progress_done = (SELECT coalesce(sum(done), 0) FROM job_shards WHERE job_id = $1), \
           progress_stage = coalesce($4, progress_stage), \
           lease_owner = CASE WHEN NOT EXISTS (SELECT 1 FROM job_shards WHERE job_id = $1 AND status <> 'done') \
             THEN $2 ELSE lease_owner END, \
           lease_expires_at = CASE WHEN NOT EXISTS (SELECT 1 FROM job_shards WHERE job_id = $1 AND status <> 'done') \
             THEN now() + make_interval(secs => $3) ELSE lease_expires_at END \
         WHERE id = $1 \
         RETURNING (SELECT count(*) FROM job_shards WHERE job_id = $1 AND status <> 'done')",
    )
    .bind(id)
    .bind(token)
    .bind(secs(lease))
    .bind(stage)
    .fetch_one(&mut *tx)
    .await
    .map_err(db)?;
    tx.commit().await.map_err(db)?;
    Ok(if remaining == 0 {
        ShardDone::Last
    } else {
        ShardDone::Stored
    })
}

/// The outputs of every shard of a job, in shard order.
pub(crate) async fn shard_outputs(pool: &PgPool, id: Uuid) -> StoreResult<Vec<String>> {
    let outputs: Vec<Option<String>> =
        sqlx::query_scalar("SELECT output FROM job_shards WHERE job_id = $1 ORDER BY index")
            .bind(id)
            .fetch_all(pool)
            .await
            .map_err(db)?;
    outputs
        .into_iter()
        .enumerate()
        .map(|(i, o)| {
            o.ok_or_else(|| StoreError::Corrupt(format!("job {id}: shard {i} has no output")))
        })
        .collect()
}

/// Fails a job from one of its shards (the others' outputs are dropped).
pub(crate) async fn fail_sharded(pool: &PgPool, id: Uuid, reason: &str) -> StoreResult<()> {
    sqlx::query(
        "UPDATE jobs SET status = 'failed', error = $2, finished_at = now(), lease_owner = NULL, \
           lease_expires_at = NULL WHERE id = $1 AND status IN ('queued', 'running')",
    )
    .bind(id)
    .bind(reason)
    .execute(pool)
    .await
    .map_err(db)?;
    Ok(())
}

/// Cancels a job: a queued or sharded one ends at once (running shards stop at their next
/// renewal), a running whole job is asked to stop. `None` when it was not unfinished.
pub(crate) async fn cancel(pool: &PgPool, id: Uuid) -> StoreResult<Option<JobRecord>> {
    let row = sqlx::query(&format!(
        "UPDATE jobs SET cancel_requested = true, \
           status = CASE WHEN status = 'queued' OR sharded THEN 'cancelled' ELSE status END, \
           finished_at = CASE WHEN status = 'queued' OR sharded THEN now() ELSE finished_at END \
         WHERE id = $1 AND status IN ('queued', 'running') RETURNING {RECORD_COLUMNS}"
    ))
    .bind(id)
    .fetch_optional(pool)
    .await
    .map_err(db)?;
    row.as_ref().map(record_from_row).transpose()
}
