//! The shared job store: PostgreSQL tables (`migrations/`, applied at start-up) that every
//! replica reads and writes.
//!
//! Records are columns of `jobs`; inputs and results are documents, kept as the exact bytes
//! and the media type the API and the job kinds wrote (JSONB would reorder keys and lose
//! `-0.0`, and the API serves the stored bytes): `input_document` and `input_type`,
//! `result_document` and `result_type`. Rows written before those columns hold a JSONB
//! `input` and a text `result`, read back as JSON documents. Figures are rows of
//! `job_figures`. The queue's claims and leases are in
//! [`super::SharedQueue`], on the same pool.

use std::time::Duration;

use futures::FutureExt;
use futures::future::BoxFuture;
use sqlx::postgres::{PgConnection, PgPool, PgPoolOptions, PgRow};
use sqlx::{Executor, Postgres, QueryBuilder, Row};
use uuid::Uuid;

use super::store::{JobFilter, JobPage, JobStore, StoreError, StoreResult};
use super::{
    DeliveryState, Document, Figure, IdempotencyKey, Insertion, JobRecord, JobStatus, Notification,
    Progress, is_valid_figure_name,
};

/// The columns of a [`JobRecord`], in the order [`record_from_row`] reads them.
pub(crate) const RECORD_COLUMNS: &str = "id, kind, status, progress_done, progress_total, \
     created_at, started_at, finished_at, error, figures, attempts, idempotency_key, \
     idempotency_fingerprint, idempotency_expires_at, name, labels, request_id, progress_stage, \
     notify";

/// The columns of a job's input, in the order [`input_from_row`] reads them.
pub(crate) const INPUT_COLUMNS: &str = "input, input_document, input_type";

/// How long a request waits for a connection before the store reports itself unavailable.
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(3);

/// A [`JobStore`] on a PostgreSQL database.
#[derive(Debug, Clone)]
pub struct PgStore {
    pool: PgPool,
}

/// SQLSTATE of a database server out of disk space.
const DISK_FULL: &str = "53100";

/// SQLSTATEs of a server that is going away or not accepting connections yet (class 08 is
/// every connection exception).
fn is_unavailable_code(code: &str) -> bool {
    code.starts_with("08") || matches!(code, "57P01" | "57P02" | "57P03")
}

/// A store error for a database error: [`StoreError::Full`] for a full disk,
/// [`StoreError::Unavailable`] for a server that cannot be reached.
pub(crate) fn db(error: sqlx::Error) -> StoreError {
    if let sqlx::Error::Database(database) = &error
        && let Some(code) = database.code()
    {
        if code == DISK_FULL {
            return StoreError::Full(format!("database: {error}"));
        }
        if is_unavailable_code(&code) {
            return StoreError::Unavailable(format!("database: {error}"));
        }
    }
    match error {
        sqlx::Error::PoolTimedOut
        | sqlx::Error::PoolClosed
        | sqlx::Error::Io(_)
        | sqlx::Error::Tls(_)
        | sqlx::Error::WorkerCrashed => StoreError::Unavailable(format!("database: {error}")),
        sqlx::Error::ColumnDecode { .. } | sqlx::Error::Decode(_) => {
            StoreError::Corrupt(error.to_string())
        }
        other => StoreError::Io(format!("database: {other}")),
    }
}

/// A job record from a row selected with [`RECORD_COLUMNS`].
pub(crate) fn record_from_row(row: &PgRow) -> StoreResult<JobRecord> {
    let status: String = row.try_get("status").map_err(db)?;
    let count = |name: &str| -> StoreResult<u64> {
        let value: i64 = row.try_get(name).map_err(db)?;
        u64::try_from(value).map_err(|_| StoreError::Corrupt(format!("{name} = {value}")))
    };
    let attempts: i32 = row.try_get("attempts").map_err(db)?;
    let idempotency = match (
        row.try_get("idempotency_key").map_err(db)?,
        row.try_get("idempotency_fingerprint").map_err(db)?,
        row.try_get("idempotency_expires_at").map_err(db)?,
    ) {
        (Some(key), Some(fingerprint), Some(expires_at)) => Some(IdempotencyKey {
            key,
            fingerprint,
            expires_at,
        }),
        _ => None,
    };
    Ok(JobRecord {
        id: row.try_get("id").map_err(db)?,
        kind: row.try_get("kind").map_err(db)?,
        status: status.parse().map_err(StoreError::Corrupt)?,
        progress: Progress {
            done: count("progress_done")?,
            total: count("progress_total")?,
        },
        created_at: row.try_get("created_at").map_err(db)?,
        started_at: row.try_get("started_at").map_err(db)?,
        finished_at: row.try_get("finished_at").map_err(db)?,
        error: row.try_get("error").map_err(db)?,
        figures: row.try_get("figures").map_err(db)?,
        attempts: u32::try_from(attempts)
            .map_err(|_| StoreError::Corrupt(format!("attempts = {attempts}")))?,
        idempotency,
        name: row.try_get("name").map_err(db)?,
        labels: json_column(row, "labels")?.unwrap_or_default(),
        request_id: row.try_get("request_id").map_err(db)?,
        stage: row.try_get("progress_stage").map_err(db)?,
        notify: json_column(row, "notify")?,
    })
}

/// The input of a row selected with [`INPUT_COLUMNS`]: its document, or the JSONB input of
/// a row written before documents had columns of their own.
pub(crate) fn input_from_row(row: &PgRow) -> StoreResult<Document> {
    let bytes: Option<Vec<u8>> = row.try_get("input_document").map_err(db)?;
    let media_type: Option<String> = row.try_get("input_type").map_err(db)?;
    if let (Some(bytes), Some(media_type)) = (bytes, media_type) {
        return Ok(Document::new(media_type, bytes));
    }
    let value: Option<serde_json::Value> = row.try_get("input").map_err(db)?;
    value
        .map(|value| Document::from_json(&value))
        .ok_or_else(|| StoreError::Corrupt("a job row without its input".to_owned()))
}

/// A JSONB column read as `T` (none for SQL null).
fn json_column<T: serde::de::DeserializeOwned>(row: &PgRow, name: &str) -> StoreResult<Option<T>> {
    let value: Option<serde_json::Value> = row.try_get(name).map_err(db)?;
    value
        .map(|value| {
            serde_json::from_value(value).map_err(|e| StoreError::Corrupt(format!("{name}: {e}")))
        })
        .transpose()
}

/// A job's notification as its three columns: the document, its state and when it is due.
pub(crate) fn notify_columns(
    notify: Option<&Notification>,
    created_at: time::OffsetDateTime,
) -> StoreResult<(
    Option<serde_json::Value>,
    Option<&'static str>,
    Option<time::OffsetDateTime>,
)> {
    let Some(notify) = notify else {
        return Ok((None, None, None));
    };
    let document =
        serde_json::to_value(notify).map_err(|e| StoreError::Corrupt(format!("notify: {e}")))?;
    let due = (notify.state == DeliveryState::Pending)
        .then(|| notify.next_attempt_at.unwrap_or(created_at));
    Ok((Some(document), Some(notify.state.as_str()), due))
}

/// The job holding the live idempotency key `key`.
pub(crate) async fn key_holder<'c>(
    executor: impl Executor<'c, Database = Postgres>,
    key: &str,
) -> StoreResult<Option<JobRecord>> {
    let row = sqlx::query(&format!(
        "SELECT {RECORD_COLUMNS} FROM jobs \
         WHERE idempotency_key = $1 AND idempotency_expires_at > now()"
    ))
    .bind(key)
    .fetch_optional(executor)
    .await
    .map_err(db)?;
    row.as_ref().map(record_from_row).transpose()
}

/// Takes `key` from the job whose key expired, if one holds it (in the caller's
/// transaction, before a new job takes the key).
pub(crate) async fn release_expired_key(conn: &mut PgConnection, key: &str) -> StoreResult<()> {
    sqlx::query(
        "UPDATE jobs SET idempotency_key = NULL, idempotency_fingerprint = NULL, \
         idempotency_expires_at = NULL \
         WHERE idempotency_key = $1 AND idempotency_expires_at <= now()",
    )
    .bind(key)
    .execute(conn)
    .await
    .map_err(db)?;
    Ok(())
}

/// The idempotency columns of a new job, to bind.
pub(crate) fn key_columns(
    record: &JobRecord,
) -> (Option<&str>, Option<&str>, Option<time::OffsetDateTime>) {
    match &record.idempotency {
        Some(key) => (
            Some(key.key.as_str()),
            Some(key.fingerprint.as_str()),
            Some(key.expires_at),
        ),
        None => (None, None, None),
    }
}

pub(crate) fn to_i64(value: u64) -> i64 {
    i64::try_from(value).unwrap_or(i64::MAX)
}

/// Stores a job's result document and figures (in the caller's transaction).
pub(crate) async fn write_result(
    conn: &mut PgConnection,
    id: Uuid,
    result: Document,
    figures: &[Figure],
) -> StoreResult<()> {
    for figure in figures {
        if !is_valid_figure_name(&figure.name) {
            return Err(StoreError::Corrupt(format!(
                "invalid figure name '{}'",
                figure.name
            )));
        }
        sqlx::query(
            "INSERT INTO job_figures (job_id, name, svg) VALUES ($1, $2, $3) \
             ON CONFLICT (job_id, name) DO UPDATE SET svg = EXCLUDED.svg",
        )
        .bind(id)
        .bind(&figure.name)
        .bind(&figure.svg)
        .execute(&mut *conn)
        .await
        .map_err(db)?;
    }
    let updated = sqlx::query(
        "UPDATE jobs SET result = NULL, result_document = $2, result_type = $3 WHERE id = $1",
    )
    .bind(id)
    .bind(result.bytes)
    .bind(result.media_type)
    .execute(&mut *conn)
    .await
    .map_err(db)?;
    if updated.rows_affected() == 0 {
        return Err(StoreError::NotFound(id));
    }
    Ok(())
}

impl PgStore {
    /// Connects to `url` (a `postgres://` URL) with up to `max_connections` connections and
    /// applies the committed migrations (concurrent replicas wait for each other).
    pub async fn connect(url: &str, max_connections: u32) -> StoreResult<Self> {
        let pool = PgPoolOptions::new()
            .max_connections(max_connections)
            .acquire_timeout(ACQUIRE_TIMEOUT)
            .connect(url)
            .await
            .map_err(db)?;
        sqlx::migrate!("./migrations")
            .run(&pool)
            .await
            .map_err(|e| StoreError::Io(format!("applying migrations: {e}")))?;
        Ok(Self { pool })
    }

    pub fn pool(&self) -> &PgPool {
        &self.pool
    }
}

/// Appends the `WHERE` clause of a listing; `keyset` adds the page's start.
fn push_filter<'a>(
    query: &mut QueryBuilder<'a, Postgres>,
    filter: &'a JobFilter,
    keyset: bool,
) -> StoreResult<()> {
    query.push(" WHERE true");
    if let Some(kind) = &filter.kind {
        query.push(" AND kind = ").push_bind(kind);
    }
    if let Some(status) = filter.status {
        query.push(" AND status = ").push_bind(status.as_str());
    }
    if !filter.labels.is_empty() {
        let labels = serde_json::to_value(&filter.labels)
            .map_err(|e| StoreError::Corrupt(format!("labels: {e}")))?;
        query.push(" AND labels @> ").push_bind(labels);
    }
    if keyset && let Some((created_at, id)) = filter.after {
        query
            .push(" AND (created_at, id) < (")
            .push_bind(created_at)
            .push(", ")
            .push_bind(id)
            .push(")");
    }
    Ok(())
}

impl JobStore for PgStore {
    fn insert(&self, record: JobRecord, input: Document) -> BoxFuture<'_, StoreResult<Insertion>> {
        async move {
            let mut tx = self.pool.begin().await.map_err(db)?;
            if let Some(key) = &record.idempotency {
                release_expired_key(&mut tx, &key.key).await?;
            }
            let (key, fingerprint, expires_at) = key_columns(&record);
            let (notify, notify_state, notify_due_at) =
                notify_columns(record.notify.as_ref(), record.created_at)?;
            let labels = serde_json::to_value(&record.labels)
                .map_err(|e| StoreError::Corrupt(format!("labels: {e}")))?;
            // A concurrent insert with the same key is waited for: this one then stores
            // nothing, and the other's job is the answer.
            let inserted = sqlx::query(
                "INSERT INTO jobs (id, kind, status, progress_done, progress_total, created_at, \
                 started_at, finished_at, error, figures, attempts, input_document, input_type, \
                 idempotency_key, idempotency_fingerprint, idempotency_expires_at, name, labels, \
                 request_id, notify, notify_state, notify_due_at) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, \
                 $16, $17, $18, $19, $20, $21, $22) \
                 ON CONFLICT (idempotency_key) DO NOTHING",
            )
            .bind(record.id)
            .bind(&record.kind)
            .bind(record.status.as_str())
            .bind(to_i64(record.progress.done))
            .bind(to_i64(record.progress.total))
            .bind(record.created_at)
            .bind(record.started_at)
            .bind(record.finished_at)
            .bind(&record.error)
            .bind(&record.figures)
            .bind(i32::try_from(record.attempts).unwrap_or(i32::MAX))
            .bind(input.bytes)
            .bind(input.media_type)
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
            if inserted.rows_affected() == 1 {
                tx.commit().await.map_err(db)?;
                return Ok(Insertion::Stored);
            }
            drop(tx);
            let holder = match key {
                Some(key) => key_holder(&self.pool, key).await?,
                None => None,
            };
            Ok(holder.map_or(Insertion::InFlight, |r| Insertion::Existing(Box::new(r))))
        }
        .boxed()
    }

    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        async move { key_holder(&self.pool, &key).await }.boxed()
    }

    fn update(&self, record: JobRecord) -> BoxFuture<'_, StoreResult<()>> {
        async move {
            let updated = sqlx::query(
                "UPDATE jobs SET status = $2, progress_done = $3, progress_total = $4, \
                 started_at = $5, finished_at = $6, error = $7, figures = $8, attempts = $9, \
                 progress_stage = $10 WHERE id = $1",
            )
            .bind(record.id)
            .bind(record.status.as_str())
            .bind(to_i64(record.progress.done))
            .bind(to_i64(record.progress.total))
            .bind(record.started_at)
            .bind(record.finished_at)
            .bind(&record.error)
            .bind(&record.figures)
            .bind(i32::try_from(record.attempts).unwrap_or(i32::MAX))
            .bind(&record.stage)
            .execute(&self.pool)
            .await
            .map_err(db)?;
            if updated.rows_affected() == 0 {
                return Err(StoreError::NotFound(record.id));
            }
            Ok(())
        }
        .boxed()
    }

    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        async move {
            let row = sqlx::query(&format!("SELECT {RECORD_COLUMNS} FROM jobs WHERE id = $1"))
                .bind(id)
                .fetch_optional(&self.pool)
                .await
                .map_err(db)?;
            row.as_ref().map(record_from_row).transpose()
        }
        .boxed()
    }

    fn list(&self, filter: JobFilter) -> BoxFuture<'_, StoreResult<JobPage>> {
        async move {
            let mut count = QueryBuilder::new("SELECT count(*) FROM jobs");
            push_filter(&mut count, &filter, false)?;
            let total: i64 = count
                .build_query_scalar()
                .fetch_one(&self.pool)
                .await
                .map_err(db)?;
            let mut page = QueryBuilder::new(format!("SELECT {RECORD_COLUMNS} FROM jobs"));
            push_filter(&mut page, &filter, true)?;
            page.push(" ORDER BY created_at DESC, id DESC LIMIT ")
                .push_bind(to_i64(filter.limit as u64))
                .push(" OFFSET ")
                .push_bind(to_i64(filter.offset as u64));
            let rows = page.build().fetch_all(&self.pool).await.map_err(db)?;
            Ok(JobPage {
                jobs: rows
                    .iter()
                    .map(record_from_row)
                    .collect::<StoreResult<_>>()?,
                total: usize::try_from(total).unwrap_or(0),
            })
        }
        .boxed()
    }

    fn finished_before(
        &self,
        cutoff: time::OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        async move {
            sqlx::query_scalar(
                "SELECT id FROM jobs WHERE status IN ('succeeded', 'failed', 'cancelled') \
                 AND finished_at < $1",
            )
            .bind(cutoff)
            .fetch_all(&self.pool)
            .await
            .map_err(db)
        }
        .boxed()
    }

    fn unfinished(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        async move {
            let rows = sqlx::query(&format!(
                "SELECT {RECORD_COLUMNS} FROM jobs WHERE status IN ('queued', 'running') \
                 ORDER BY created_at, id"
            ))
            .fetch_all(&self.pool)
            .await
            .map_err(db)?;
            rows.iter().map(record_from_row).collect()
        }
        .boxed()
    }

    fn counts(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, usize)>>> {
        async move {
            let rows: Vec<(String, i64)> =
                sqlx::query_as("SELECT status, count(*) FROM jobs GROUP BY status")
                    .fetch_all(&self.pool)
                    .await
                    .map_err(db)?;
            Ok(JobStatus::ALL
                .into_iter()
                .map(|status| {
                    let n = rows
                        .iter()
                        .find(|(s, _)| s == status.as_str())
                        .map_or(0, |(_, n)| usize::try_from(*n).unwrap_or(0));
                    (status, n)
                })
                .collect())
        }
        .boxed()
    }

    fn input(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Document>> {
        async move {
            let row = sqlx::query(&format!("SELECT {INPUT_COLUMNS} FROM jobs WHERE id = $1"))
                .bind(id)
                .fetch_optional(&self.pool)
                .await
                .map_err(db)?
                .ok_or(StoreError::NotFound(id))?;
            input_from_row(&row)
        }
        .boxed()
    }

    fn put_result(
        &self,
        id: Uuid,
        result: Document,
        figures: Vec<Figure>,
    ) -> BoxFuture<'_, StoreResult<()>> {
        async move {
            let mut tx = self.pool.begin().await.map_err(db)?;
            write_result(&mut tx, id, result, &figures).await?;
            tx.commit().await.map_err(db)
        }
        .boxed()
    }

    fn result(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Document>>> {
        async move {
            let row =
                sqlx::query("SELECT result, result_document, result_type FROM jobs WHERE id = $1")
                    .bind(id)
                    .fetch_optional(&self.pool)
                    .await
                    .map_err(db)?;
            let Some(row) = row else {
                return Ok(None);
            };
            let bytes: Option<Vec<u8>> = row.try_get("result_document").map_err(db)?;
            let media_type: Option<String> = row.try_get("result_type").map_err(db)?;
            if let (Some(bytes), Some(media_type)) = (bytes, media_type) {
                return Ok(Some(Document::new(media_type, bytes)));
            }
            let text: Option<String> = row.try_get("result").map_err(db)?;
            Ok(text.map(|text| Document::json(text.into_bytes())))
        }
        .boxed()
    }

    fn figure(&self, id: Uuid, name: String) -> BoxFuture<'_, StoreResult<Option<String>>> {
        async move {
            sqlx::query_scalar("SELECT svg FROM job_figures WHERE job_id = $1 AND name = $2")
                .bind(id)
                .bind(name)
                .fetch_optional(&self.pool)
                .await
                .map_err(db)
        }
        .boxed()
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        async move {
            // Figures and shards go with the job (ON DELETE CASCADE).
            let deleted = sqlx::query("DELETE FROM jobs WHERE id = $1")
                .bind(id)
                .execute(&self.pool)
                .await
                .map_err(db)?;
            Ok(deleted.rows_affected() > 0)
        }
        .boxed()
    }

    fn claim_due_notifications(
        &self,
        now: time::OffsetDateTime,
        lease: Duration,
        limit: usize,
    ) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        async move {
            let rows = sqlx::query(&format!(
                "UPDATE jobs SET notify_due_at = $2 WHERE id IN (SELECT id FROM jobs \
                 WHERE notify_state = 'pending' AND notify_due_at <= $1 \
                 AND status IN ('succeeded', 'failed', 'cancelled') \
                 ORDER BY notify_due_at LIMIT $3 FOR UPDATE SKIP LOCKED) \
                 RETURNING {RECORD_COLUMNS}"
            ))
            .bind(now)
            .bind(now + lease)
            .bind(to_i64(limit as u64))
            .fetch_all(&self.pool)
            .await
            .map_err(db)?;
            rows.iter().map(record_from_row).collect()
        }
        .boxed()
    }

    fn set_notification(&self, id: Uuid, notify: Notification) -> BoxFuture<'_, StoreResult<()>> {
        async move {
            let (document, state, due) =
                notify_columns(Some(&notify), time::OffsetDateTime::now_utc())?;
            let updated = sqlx::query(
                "UPDATE jobs SET notify = $2, notify_state = $3, notify_due_at = $4 WHERE id = $1",
            )
            .bind(id)
            .bind(document)
            .bind(state)
            .bind(due)
            .execute(&self.pool)
            .await
            .map_err(db)?;
            if updated.rows_affected() == 0 {
                return Err(StoreError::NotFound(id));
            }
            Ok(())
        }
        .boxed()
    }

    fn check_writable(&self) -> BoxFuture<'_, StoreResult<()>> {
        async move {
            let writable: bool = sqlx::query_scalar(
                "SELECT NOT pg_is_in_recovery() \
                 AND current_setting('transaction_read_only') = 'off'",
            )
            .fetch_one(&self.pool)
            .await
            .map_err(db)?;
            if writable {
                Ok(())
            } else {
                Err(StoreError::Io("the database is read-only".to_owned()))
            }
        }
        .boxed()
    }
}
