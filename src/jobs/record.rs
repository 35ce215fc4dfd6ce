//! What the store keeps about a job: kind, status, progress, timestamps, error, figures, the
//! idempotency key it was submitted with, its name and labels, the request that created it
//! and the state of its completion notification.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

/// Lifecycle of a job: `queued -> running -> succeeded | failed | cancelled`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    pub const ALL: [JobStatus; 5] = [
        JobStatus::Queued,
        JobStatus::Running,
        JobStatus::Succeeded,
        JobStatus::Failed,
        JobStatus::Cancelled,
    ];

    /// Succeeded, failed or cancelled: nothing will change any more.
    pub fn is_finished(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }

    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }
}

impl std::fmt::Display for JobStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for JobStatus {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        JobStatus::ALL
            .into_iter()
            .find(|status| status.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown status '{s}' (known: queued, running, succeeded, failed, cancelled)"
                )
            })
    }
}

/// Units of work done out of the total (trials, points); `total` is 0 until known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Progress {
    pub done: u64,
    pub total: u64,
}

/// One job as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    pub id: Uuid,
    /// The job kind (`experiment`, `reconstruction`, `triangulation`).
    pub kind: String,
    pub status: JobStatus,
    pub progress: Progress,
    /// What the running job is doing, in its kind's words (`triangulating`), once it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<String>,
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339::option", default)]
    pub started_at: Option<OffsetDateTime>,
    #[serde(with = "time::serde::rfc3339::option", default)]
    pub finished_at: Option<OffsetDateTime>,
    /// Why the job failed, for `failed` jobs.
    #[serde(default)]
    pub error: Option<String>,
    /// Names of the stored SVG figures (without `.svg`).
    #[serde(default)]
    pub figures: Vec<String>,
    /// How many times the job was started (a restart re-runs unfinished jobs).
    #[serde(default)]
    pub attempts: u32,
    /// The submitter's idempotency key, while the job keeps it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idempotency: Option<IdempotencyKey>,
    /// The submitter's name for the job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The submitter's labels (key to value), for filtering listings.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub labels: BTreeMap<String, String>,
    /// The id of the HTTP request that submitted the job (`X-Request-Id`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    /// Where to announce the job's end, and how that went.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notify: Option<Notification>,
}

/// The current time to the microsecond, as PostgreSQL keeps it: a record written there reads
/// back as it was answered at submission.
fn now_to_the_microsecond() -> OffsetDateTime {
    let now = OffsetDateTime::now_utc();
    now.replace_microsecond(now.microsecond()).unwrap_or(now)
}

impl JobRecord {
    /// A new queued job.
    pub fn new(kind: &str) -> Self {
        Self {
            id: Uuid::new_v4(),
            kind: kind.to_owned(),
            status: JobStatus::Queued,
            progress: Progress::default(),
            stage: None,
            created_at: now_to_the_microsecond(),
            started_at: None,
            finished_at: None,
            error: None,
            figures: Vec::new(),
            attempts: 0,
            idempotency: None,
            name: None,
            labels: BTreeMap::new(),
            request_id: None,
            notify: None,
        }
    }
}

/// A job's completion notification: a URL that gets the job document by `POST` once the job
/// has ended, the attempts made and what is left to do.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Notification {
    pub url: String,
    /// The key of the body's HMAC-SHA256 signature, when the submitter gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secret: Option<String>,
    pub state: DeliveryState,
    #[serde(default)]
    pub attempts: Vec<DeliveryAttempt>,
    /// When the next attempt is due (once the job has ended); none before the first.
    #[serde(with = "time::serde::rfc3339::option", default)]
    pub next_attempt_at: Option<OffsetDateTime>,
}

impl Notification {
    /// A notification not tried yet.
    pub fn new(url: String, secret: Option<String>) -> Self {
        Self {
            url,
            secret,
            state: DeliveryState::Pending,
            attempts: Vec::new(),
            next_attempt_at: None,
        }
    }
}

/// Where a notification stands: `pending` until an attempt succeeds (`delivered`) or the
/// last allowed one fails (`failed`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DeliveryState {
    Pending,
    Delivered,
    Failed,
}

impl DeliveryState {
    pub fn as_str(self) -> &'static str {
        match self {
            DeliveryState::Pending => "pending",
            DeliveryState::Delivered => "delivered",
            DeliveryState::Failed => "failed",
        }
    }
}

/// One attempt to deliver a notification: when, and the HTTP status it got or why it got
/// none.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct DeliveryAttempt {
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub at: OffsetDateTime,
    /// The receiver's HTTP status.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<u16>,
    /// Why no status came back (connection refused, timeout, address not allowed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A job's idempotency key.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct IdempotencyKey {
    /// The key as the submitter gave it.
    pub key: String,
    /// A digest of the submission (lowercase hex), equal for equal submissions.
    pub fingerprint: String,
    /// Until when the key finds this job; after that it is free for a new one.
    #[serde(with = "time::serde::rfc3339")]
    pub expires_at: OffsetDateTime,
}

impl IdempotencyKey {
    /// True while the key still finds its job.
    pub fn is_live(&self, now: OffsetDateTime) -> bool {
        self.expires_at > now
    }

    /// True when `other` carries the same key for the same submission.
    pub fn same_submission(&self, other: &IdempotencyKey) -> bool {
        self.key == other.key && self.fingerprint == other.fingerprint
    }
}
