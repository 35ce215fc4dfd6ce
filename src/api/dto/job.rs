//! Job resources as the API shows them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

use crate::jobs::{DeliveryAttempt, DeliveryState, JobPage, JobRecord, JobStatus, Notification};

/// Where to find a job's parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobLinks {
    #[serde(rename = "self")]
    pub self_: String,
    pub result: String,
    pub figures: String,
    pub events: String,
    pub cancel: String,
    /// The stored input (`GET`).
    pub input: String,
    /// A new job from the input (`POST`, with optional overrides).
    pub rerun: String,
}

/// A job's progress: units of work `done` out of `total` (0 until known), their
/// `fraction`, the `stage` the job names, and once measurable when it is likely finished
/// (from the rate of its work so far).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProgressDto {
    pub done: u64,
    pub total: u64,
    /// `done / total`, 0 to 1; null while the total is unknown.
    pub fraction: Option<f64>,
    /// What the running job is doing, in its kind's words: an experiment `simulating` and
    /// `summarising`; a reconstruction `estimating pairs`, `averaging the viewing graph`,
    /// `triangulating`, `evaluating`; a triangulation `triangulating`; a sharded job
    /// `assembling`. Null before the job names one and once it has ended.
    pub stage: Option<String>,
    /// RFC 3339: the start plus the time so far scaled by `total / done`, for a running job
    /// with part of its work done; null otherwise.
    pub estimated_finish_at: Option<String>,
}

impl ProgressDto {
    /// The progress of `record` as of `now`.
    pub fn of(record: &JobRecord, now: OffsetDateTime) -> Self {
        let p = record.progress;
        let fraction = (p.total > 0).then(|| (p.done as f64 / p.total as f64).min(1.0));
        let estimated_finish_at = match (record.status, record.started_at) {
            (JobStatus::Running, Some(started)) if p.done > 0 && p.total > p.done => {
                let elapsed = (now - started).max(time::Duration::ZERO);
                let scale = p.total as f64 / p.done as f64;
                Some(rfc3339(started + elapsed * scale))
            }
            _ => None,
        };
        Self {
            done: p.done,
            total: p.total,
            fraction,
            // A stage describes running work: an ended job names none, whichever way it
            // ended (a cancelled shard may leave its last stage stored).
            stage: (!record.status.is_finished())
                .then(|| record.stage.clone())
                .flatten(),
            estimated_finish_at,
        }
    }
}

/// A job: kind, status, progress, timestamps (RFC 3339), error, name, labels, its
/// notification and links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11", "kind": "experiment", "status": "running",
    "progress": {"done": 120, "total": 1000, "fraction": 0.12, "stage": "simulating",
                 "estimated_finish_at": "2026-12-14T04:01:14Z"},
    "created_at": "2026-12-14T04:00:00Z", "started_at": "2026-12-14T04:00:01Z",
    "finished_at": null, "error": null, "figures": [], "attempts": 1,
    "name": "fig3 rerun", "labels": {"team": "vision"}, "request_id": "4b1f0c9e-2d7a-4c55-8a0e-6f1d2c3b4a59",
    "notify": {"url": "https://hooks.example.com/trilab", "signed": true, "state": "pending",
               "attempts": [], "next_attempt_at": null},
    "links": {"self": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11",
              "result": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/result",
              "figures": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/figures",
              "events": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/events",
              "cancel": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/cancel",
              "input": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/input",
              "rerun": "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/rerun"}
}))]
pub struct JobDto {
    pub id: Uuid,
    pub kind: String,
    pub status: JobStatus,
    pub progress: ProgressDto,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    /// Why the job failed.
    pub error: Option<String>,
    /// Names of the job's SVG figures.
    pub figures: Vec<String>,
    /// How many times the job was started (restarts re-run unfinished jobs).
    pub attempts: u32,
    /// The submitter's name for the job.
    pub name: Option<String>,
    /// The submitter's labels.
    pub labels: BTreeMap<String, String>,
    /// The `X-Request-Id` of the request that submitted the job (its log lines carry it).
    pub request_id: Option<String>,
    /// The completion notification, when the submission asked for one.
    pub notify: Option<NotificationDto>,
    pub links: JobLinks,
}

pub(crate) fn rfc3339(t: time::OffsetDateTime) -> String {
    t.format(&Rfc3339).unwrap_or_default()
}

impl From<&JobRecord> for JobDto {
    fn from(r: &JobRecord) -> Self {
        let base = format!("/v1/jobs/{}", r.id);
        Self {
            id: r.id,
            kind: r.kind.clone(),
            status: r.status,
            progress: ProgressDto::of(r, OffsetDateTime::now_utc()),
            created_at: rfc3339(r.created_at),
            started_at: r.started_at.map(rfc3339),
            finished_at: r.finished_at.map(rfc3339),
            error: r.error.clone(),
            figures: r.figures.clone(),
            attempts: r.attempts,
            name: r.name.clone(),
            labels: r.labels.clone(),
            request_id: r.request_id.clone(),
            notify: r.notify.as_ref().map(NotificationDto::from),
            links: JobLinks {
                result: format!("{base}/result"),
                figures: format!("{base}/figures"),
                events: format!("{base}/events"),
                cancel: format!("{base}/cancel"),
                input: format!("{base}/input"),
                rerun: format!("{base}/rerun"),
                self_: base,
            },
        }
    }
}

/// Query of `GET /v1/jobs`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct JobQuery {
    /// Only jobs of this kind (`experiment`, `reconstruction`, `triangulation`); another
    /// value is a 400.
    pub kind: Option<String>,
    /// Only jobs in this status.
    pub status: Option<JobStatus>,
    /// Only jobs with every one of these labels: comma-separated `key=value` pairs
    /// (`team=vision,run=7`).
    #[param(
        pattern = r"^[a-z0-9][a-z0-9._/-]{0,62}=[A-Za-z0-9._-]{0,63}(,[a-z0-9][a-z0-9._/-]{0,62}=[A-Za-z0-9._-]{0,63})*$"
    )]
    pub label: Option<String>,
    /// The `next_page_token` of the page before: the page after it (keyset paging, stable
    /// while jobs are added). Not with `offset`.
    #[param(pattern = r"^[0-9]{1,16}\.[0-9a-f]{32}$")]
    pub page_token: Option<String>,
    /// Jobs to skip (newest first). Default 0.
    #[param(minimum = 0)]
    pub offset: Option<usize>,
    /// Page size, 1 to 500. Default 50.
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<usize>,
}

/// Largest page of `GET /v1/jobs`.
pub const MAX_PAGE: usize = 500;
/// Default page of `GET /v1/jobs`.
pub const DEFAULT_PAGE: usize = 50;

/// One page of jobs, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"jobs": [], "total": 0, "offset": 0, "limit": 50, "next_page_token": null}))]
pub struct JobListDto {
    pub jobs: Vec<JobDto>,
    /// Jobs matching the filter, over every page.
    pub total: usize,
    pub offset: usize,
    pub limit: usize,
    /// Gives the next page as `page_token`; null on the last page.
    pub next_page_token: Option<String>,
}

impl JobListDto {
    /// One page of `limit` jobs from `page`, which holds one more when there is a page after.
    pub fn new(page: &JobPage, offset: usize, limit: usize) -> Self {
        let jobs: Vec<JobDto> = page.jobs.iter().take(limit).map(JobDto::from).collect();
        let next_page_token = (page.jobs.len() > limit)
            .then(|| page.jobs.get(limit.saturating_sub(1)))
            .flatten()
            .map(|last| page_token(last.created_at, last.id));
        Self {
            jobs,
            total: page.total,
            offset,
            limit,
            next_page_token,
        }
    }
}

/// The token of the page after the job created at `created_at` with `id`: its creation time
/// in microseconds since the epoch and its id. Opaque to clients.
pub fn page_token(created_at: OffsetDateTime, id: Uuid) -> String {
    let micros = created_at.unix_timestamp_nanos() / 1000;
    format!("{micros}.{}", id.simple())
}

/// The keyset of a page token; `None` when `token` is not one.
pub fn parse_page_token(token: &str) -> Option<(OffsetDateTime, Uuid)> {
    let (micros, id) = token.split_once('.')?;
    let micros: i128 = micros.parse().ok()?;
    let created_at = OffsetDateTime::from_unix_timestamp_nanos(micros.checked_mul(1000)?).ok()?;
    let id = Uuid::try_parse(id).ok()?;
    Some((created_at, id))
}

/// The labels of a `label` query: comma-separated `key=value` pairs.
pub fn parse_label_query(query: &str) -> Result<BTreeMap<String, String>, String> {
    let mut labels = BTreeMap::new();
    for pair in query.split(',') {
        let (key, value) = pair
            .split_once('=')
            .ok_or_else(|| format!("label: '{}' is not key=value", pair.escape_debug()))?;
        super::job_meta::check_label_key(key).map_err(|e| format!("label: {e}"))?;
        super::job_meta::check_label_value(value).map_err(|e| format!("label: {e}"))?;
        labels.insert(key.to_owned(), value.to_owned());
    }
    Ok(labels)
}

/// A figure of a job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FigureLinkDto {
    pub name: String,
    /// `/v1/jobs/{id}/figures/{name}.svg`.
    pub href: String,
    /// `/v1/jobs/{id}/figures/{name}.png`: the same figure rasterised.
    pub png_href: String,
}

/// One server-sent event of `GET /v1/jobs/{id}/events`: `event` is `progress` each time the
/// job changes and `end` once with its final state; `data` is the job (a `JobDto`) as JSON.
/// Only the schema of the event exists as a type; the handler writes the events itself.
#[derive(Debug)]
pub struct JobEventDto;

impl utoipa::PartialSchema for JobEventDto {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, Type};
        use utoipa::openapi::{Ref, RefOr};
        let mut data = ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some("the job as JSON"))
            .build();
        data.content_media_type = "application/json".to_owned();
        data.content_schema = Some(Box::new(RefOr::Ref(Ref::from_schema_name("JobDto"))));
        ObjectBuilder::new()
            .description(Some("one server-sent event"))
            .property(
                "event",
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .enum_values(Some(["progress", "end"])),
            )
            .property("data", data)
            .required("event")
            .required("data")
            .into()
    }
}

impl ToSchema for JobEventDto {}
/// A job's notification as the API shows it (never its secret).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct NotificationDto {
    pub url: String,
    /// Whether the requests are signed.
    pub signed: bool,
    pub state: DeliveryState,
    /// Every attempt so far, oldest first.
    pub attempts: Vec<DeliveryAttempt>,
    /// When the next attempt is due, for a pending notification of an ended job.
    pub next_attempt_at: Option<String>,
}

impl From<&Notification> for NotificationDto {
    fn from(n: &Notification) -> Self {
        Self {
            url: n.url.clone(),
            signed: n.secret.is_some(),
            state: n.state,
            attempts: n.attempts.clone(),
            next_attempt_at: n.next_attempt_at.map(rfc3339),
        }
    }
}
