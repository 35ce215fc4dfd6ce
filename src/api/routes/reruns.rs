//! `/v1/jobs/{id}/input` and `/v1/jobs/{id}/rerun`: a job's stored input, and a new job of
//! the same kind from it with overrides.

use axum::extract::State;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::experiments::{ExperimentRequest, check_experiment};
use super::jobs::{record, submit_checked, submit_input};
use super::reconstructions::check_reconstruction;
use super::triangulate::check_triangulation;
use crate::api::accept::negotiate;
use crate::api::dto::job_meta::JobMeta;
use crate::api::error::{ApiError, internal};
use crate::api::extract::{JobId, OptionalJson, json_bytes, parse};
use crate::api::kinds::experiment::ExperimentJob;
use crate::api::kinds::reconstruction::ReconstructionJob;
use crate::api::kinds::triangulation::TriangulationJob;
use crate::api::problems;
use crate::api::state::AppState;
use crate::api::submission_headers::SubmissionHeaders;
use crate::api::usecase::merge_patch::merge_patch;
use crate::api::usecase::queue_errors::store_error;
use crate::api::usecase::triangulation_documents::{
    input_of, read_request, request_json, request_value,
};
use crate::io::arrow::ARROW_STREAM;
use crate::jobs::JSON;

/// The job's input as stored: the checked submission body (an experiment's resolved spec,
/// whether it was submitted by preset or by spec), in any status. A triangulation submitted
/// as an Arrow IPC stream keeps its input as one: it is sent as the JSON request it is
/// equivalent to, or as the stored stream when `Accept` prefers
/// `application/vnd.apache.arrow.stream`.
#[utoipa::path(get, path = "/v1/jobs/{id}/input", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 200, description = "the stored input document (its schema is the \
               submission body's of the job's kind, an experiment's an `ExperimentSpec`), or \
               the Arrow IPC stream of a triangulation submitted as one",
               content((serde_json::Value = "application/json",
                        example = json!({"cameras": [], "points": [], "methods": ["midpoint"]})),
                       (String = "application/vnd.apache.arrow.stream",
                        example = crate::api::routes::downloads::arrow_request_example))),
        problems::JobNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn get_input(
    State(state): State<AppState>,
    JobId(id): JobId,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let input = state.jobs.store().input(id).await.map_err(store_error)?;
    if input.is_json() {
        return Ok(json_bytes(StatusCode::OK, input.bytes));
    }
    if negotiate(&headers, &[JSON, ARROW_STREAM]).is_ok_and(|media| media == ARROW_STREAM) {
        let media_type = input.media_type;
        return Ok(([(header::CONTENT_TYPE, media_type)], input.bytes).into_response());
    }
    let limits = state.limits;
    let json = tokio::task::spawn_blocking(move || request_json(&input, &limits))
        .await
        .map_err(|e| internal("reading a job's input", e))?
        .map_err(|e| internal("reading a job's input", e))?;
    Ok(json_bytes(StatusCode::OK, json))
}

/// A new job of the same kind from the job's stored input, with the body's overrides
/// merged in (a JSON merge patch, RFC 7396: the fields to change, `null` removing one; no
/// body reruns the input as it is). The result is checked as a new submission of the kind
/// is, with the same problems, their pointers into the patched input: `202 Accepted`,
/// `Location: /v1/jobs/{id}` of the new job. Takes `Idempotency-Key` like a submission
/// (the same key and patched input give the same job). The new job keeps the name, the
/// labels and the notification target of the job it reruns.
#[utoipa::path(post, path = "/v1/jobs/{id}/rerun", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id"),
        ("Idempotency-Key" = Option<String>, Header, min_length = 1, max_length = 255,
        pattern = r"^[!-~]([ -~]*[!-~])?$",
        description = "as on a submission: the same key with the same patched input within \
        the retention answers with the job of the first request")),
    request_body(content = Option<serde_json::Value>,
        description = "a JSON merge patch (RFC 7396) of the stored input; optional",
        content_type = "application/json",
        example = json!({"methods": ["l2"]})),
    responses((status = 202, description = "the new job, accepted",
               body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id} of the new job"))),
        problems::RerunSubmission, problems::Unauthorized, problems::JobNotFound,
        problems::QueueFull, problems::InsufficientStorage,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn rerun_job(
    State(state): State<AppState>,
    JobId(id): JobId,
    headers: SubmissionHeaders,
    OptionalJson(patch): OptionalJson,
) -> Result<Response, ApiError> {
    let job = record(&state, id).await?;
    let stored = state.jobs.store().input(id).await.map_err(store_error)?;
    let limits = state.limits;
    let meta = JobMeta::of_record(&job);
    if job.kind == TriangulationJob::NAME {
        // An Arrow input stays one, patched through the JSON request it is equivalent to.
        let arrow = !stored.is_json();
        return submit_input(&state, TriangulationJob::NAME, headers, meta, move || {
            let request = match &patch {
                None if arrow => read_request(&stored, &limits)
                    .map_err(|e| internal("reading a job's input", e))?,
                _ => {
                    let mut input = request_value(&stored, &limits)
                        .map_err(|e| internal("reading a job's input", e))?;
                    if let Some(patch) = &patch {
                        merge_patch(&mut input, patch);
                    }
                    reparse(&input)?
                }
            };
            input_of(check_triangulation(limits, request)?, arrow)
        })
        .await;
    }
    let mut input: Value = stored
        .parse_json()
        .map_err(|e| internal("reading a job's input", e))?;
    if let Some(patch) = &patch {
        merge_patch(&mut input, patch);
    }
    match job.kind.as_str() {
        ReconstructionJob::NAME => {
            submit_checked(&state, ReconstructionJob::NAME, headers, meta, move || {
                check_reconstruction(limits, reparse(&input)?)
            })
            .await
        }
        ExperimentJob::NAME => {
            let datasets = state.datasets.clone();
            submit_checked(&state, ExperimentJob::NAME, headers, meta, move || {
                let request = ExperimentRequest::of_spec(reparse(&input)?);
                check_experiment(&request, &datasets, &limits).map_err(into_spec)
            })
            .await
        }
        other => Err(ApiError::Conflict(format!(
            "job {id} is of kind '{other}', which this server does not run"
        ))),
    }
}

/// `input` read as a submission body is: the same errors with the same pointers.
fn reparse<T: DeserializeOwned>(input: &Value) -> Result<T, ApiError> {
    let bytes = serde_json::to_vec(input).map_err(|e| internal("reading a job's input", e))?;
    parse(&bytes)
}

/// An experiment's input is its spec: an error at `/spec/...` of the request it was checked
/// as is at `/...` of the input.
fn into_spec(error: ApiError) -> ApiError {
    match error {
        ApiError::Invalid {
            kind,
            pointer,
            reason,
        } => {
            let pointer = match pointer.strip_prefix("/spec") {
                Some(rest) if rest.is_empty() || rest.starts_with('/') => rest.to_owned(),
                _ => pointer,
            };
            ApiError::Invalid {
                kind,
                pointer,
                reason,
            }
        }
        other => other,
    }
}
