//! `POST /v1/triangulate`: synchronous triangulation.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use axum::response::Response;

use crate::api::config::Limits;
use crate::api::dto::arrow_response::write_arrow;
use crate::api::dto::export::ExportQuery;
use crate::api::dto::export::Format;
use crate::api::dto::fields::{FieldsQuery, resolve};
use crate::api::dto::job_meta::{CarriesJobMeta, JobMeta};
use crate::api::dto::triangulate::{TriangulateRequest, TriangulateResponse};
use crate::api::dto::triangulate_columns::TriangulatedColumns;
use crate::api::dto::triangulate_json::write_json;
use crate::api::error::{ApiError, InvalidKind, internal};
use crate::api::extract::{ApiQuery, download, json_bytes};
use crate::api::extract_arrow::TriangulateBody;
use crate::api::kinds::triangulation::TriangulationJob;
use crate::api::problems;
use crate::api::routes::downloads::{
    arrow_example, arrow_request_example, csv_example, ply_example, zip_example,
};
use crate::api::routes::jobs::submit_checked;
use crate::api::state::AppState;
use crate::api::submission_headers::SubmissionHeaders;
use crate::api::usecase::export::{Export, export};
use crate::api::usecase::triangulate::triangulate as run;
use crate::triangulation::PARALLEL_THRESHOLD;

/// Triangulates every point with every requested method and reports per-view diagnostics.
///
/// The body is JSON, or an Arrow IPC stream of the observations with the rest of the
/// request as JSON in its metadata (docs/api.md, Arrow IPC streams). `format` gives the
/// result as JSON (default), an Arrow IPC stream, or one method's points as CSV, PLY or a
/// COLMAP model (docs/api.md, Output formats); without `format`, `Accept` chooses between
/// JSON and Arrow (406 when it takes neither). `fields` (or `options.fields`) selects
/// the per-point fields. Large requests are computed and serialised
/// on the blocking pool (rayon inside), so the runtime keeps answering other requests
/// meanwhile. Concurrent requests share a budget of points in flight
/// (`--max-points-in-flight`): one that would exceed it is a 503 `/problems/overloaded`
/// with `Retry-After`, one larger than the whole budget a 422 at `/points`. A request
/// still computing after `--triangulate-time-budget` seconds stops with a 503
/// `/problems/time-budget-exceeded`.
#[utoipa::path(post, path = "/v1/triangulate", tag = "triangulation",
    request_body(content(
        (TriangulateRequest = "application/json"),
        (String = "application/vnd.apache.arrow.stream", example = arrow_request_example))),
    params(ExportQuery),
    responses((status = 200, description = "one result per method (json, or arrow: one record \
               batch per method), or one method's points as a download with \
               `Content-Disposition: attachment`",
               content((TriangulateResponse = "application/json"),
                       (String = "application/vnd.apache.arrow.stream", example = arrow_example),
                       (String = "text/csv; charset=utf-8", example = csv_example),
                       (String = "application/x-ply", example = ply_example),
                       (String = "application/zip", example = zip_example))),
        problems::RejectedTriangulation, problems::NotAcceptableResult, problems::Overloaded,
        problems::Unauthorized, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn triangulate(
    State(state): State<AppState>,
    ApiQuery(query): ApiQuery<ExportQuery>,
    headers: HeaderMap,
    TriangulateBody(mut request): TriangulateBody,
) -> Result<Response, ApiError> {
    let format = query.negotiate(&headers, &[Format::Json, Format::Arrow])?;
    request.options.fields = resolve(request.options.fields, query.fields.as_deref())?;
    refuse_job_fields(request.take_meta())?;
    let held = state.budget.admit(request.points.len())?;
    let limits = state.limits;
    let budget = limits.triangulate_time_budget;
    let deadline = (Instant::now() + budget, budget);
    let metrics = Arc::clone(&state.metrics);
    let respond =
        move |request: &TriangulateRequest| -> Result<(TriangulatedColumns, Response), ApiError> {
            let columns = run(request, &limits, Some(deadline)).inspect_err(|error| {
                if matches!(error, ApiError::TimeBudgetExceeded { .. }) {
                    metrics.count_time_budget_exceeded();
                }
            })?;
            let fields = request.options.fields.unwrap_or_default();
            let method = query.method.as_deref();
            let views = columns.views();
            let methods = columns.methods(&views);
            let reply = match format {
                Format::Json => {
                    let bytes =
                        write_json(&methods, fields).map_err(|e| internal("serialising", e))?;
                    json_bytes(StatusCode::OK, bytes)
                }
                Format::Arrow if method.is_none() => download(Export {
                    bytes: write_arrow(&methods, fields)?,
                    content_type: format.content_type(),
                    filename: format!("triangulation.{}", format.extension()),
                }),
                _ => download(export(
                    request,
                    &columns.to_response(),
                    format,
                    method,
                    &limits,
                    "triangulation",
                )?),
            };
            drop(methods);
            drop(views);
            Ok((columns, reply))
        };
    let work = request.points.len() * request.methods.len().max(1);
    if work < PARALLEL_THRESHOLD {
        let (_, reply) = respond(&request)?;
        return Ok(reply);
    }
    // The points stay held until the work ends, even if the client goes away meanwhile.
    tokio::task::spawn_blocking(move || {
        let _held = held;
        let (response, reply) = respond(&request)?;
        // Freeing a large request and response takes a while: not on the response's path.
        rayon::spawn(move || drop((request, response)));
        Ok(reply)
    })
    .await
    .map_err(|e| internal("triangulating a request", e))?
}

/// Submits the same body as `POST /v1/triangulate` (JSON or Arrow) as a job, for batches
/// too large to wait for: `202 Accepted` and `Location: /v1/jobs/{id}`; the result is the
/// same document. The job's input is the request as JSON, `fields` in its options.
#[utoipa::path(post, path = "/v1/triangulations", tag = "triangulation",
    request_body(content(
        (TriangulateRequest = "application/json"),
        (String = "application/vnd.apache.arrow.stream", example = arrow_request_example))),
    params(FieldsQuery, ("Idempotency-Key" = Option<String>, Header, min_length = 1, max_length = 255,
        pattern = r"^[!-~]([ -~]*[!-~])?$",
        description = "a key of the client's choosing (draft-ietf-httpapi-idempotency-key-header), \
        as is or as a quoted string: the same key with the same body within the retention \
        (`--idempotency-retention`, default 24 h) answers with the job of the first request")),
    responses((status = 202, description = "job accepted", body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id}"))),
        problems::TriangulationSubmission, problems::Unauthorized,
        problems::QueueFull, problems::InsufficientStorage,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn submit_triangulation(
    State(state): State<AppState>,
    headers: SubmissionHeaders,
    ApiQuery(query): ApiQuery<FieldsQuery>,
    TriangulateBody(mut request): TriangulateBody,
) -> Result<axum::response::Response, ApiError> {
    request.options.fields = resolve(request.options.fields, query.fields.as_deref())?;
    let limits = state.limits;
    let meta = request.take_meta();
    submit_checked(&state, TriangulationJob::NAME, headers, meta, move || {
        check_triangulation(limits, request)
    })
    .await
}

/// A synchronous triangulation is no job: a name, labels or a notification are a 422.
fn refuse_job_fields(meta: JobMeta) -> Result<(), ApiError> {
    let field = if meta.name.is_some() {
        "/name"
    } else if !meta.labels.is_empty() {
        "/labels"
    } else if meta.notify.is_some() {
        "/notify"
    } else {
        return Ok(());
    };
    Err(ApiError::invalid(
        InvalidKind::Schema,
        field,
        "only a job takes it: submit to POST /v1/triangulations",
    ))
}

/// What a triangulation job's submission checks (a new one or a rerun); the request is the
/// job's input.
pub(super) fn check_triangulation(
    limits: Limits,
    request: TriangulateRequest,
) -> Result<TriangulateRequest, ApiError> {
    TriangulationJob { limits }
        .validate(&request)
        .map(|()| request)
}
