//! `/v1/jobs`: listing, status, results, figures, progress events, cancellation, deletion.

use std::convert::Infallible;
use std::time::Duration;

use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use futures::Stream;
use futures::StreamExt;

use crate::api::capacity;
use crate::api::dto::export::ExportQuery;
use crate::api::dto::export::Format;
use crate::api::dto::fields::resolve;
use crate::api::dto::job::{
    DEFAULT_PAGE, FigureLinkDto, JobDto, JobListDto, JobQuery, MAX_PAGE, parse_label_query,
    parse_page_token,
};
use crate::api::dto::job_meta::JobMeta;
use crate::api::dto::job_result::JobResultDto;
use crate::api::dto::triangulate_json_sorted::to_sorted_json;
use crate::api::error::{ApiError, internal};
use crate::api::extract::{ApiJsonResponse, ApiQuery, JobId, download, json_bytes};
use crate::api::kinds::KIND_NAMES;
use crate::api::kinds::triangulation::TriangulationJob;
use crate::api::problems;
use crate::api::routes::downloads::{arrow_example, csv_example, ply_example, zip_example};
use crate::api::state::AppState;
use crate::api::submission_headers::SubmissionHeaders;
use crate::api::usecase::export::{Export, export};
use crate::api::usecase::queue_errors::{queue_error, store_error};
use crate::api::usecase::report::job_page;
use crate::api::usecase::submit::CheckedInput;
use crate::api::usecase::triangulation_documents::{
    json_input_has_fields, read_request, read_response, request_value,
};
use crate::experiments::figures::figure_png;
use crate::io::report_page::REPORT_CSP;
use crate::jobs::{JobFilter, JobRecord, JobStatus};

/// The record of a job, or 404.
pub(super) async fn record(state: &AppState, id: uuid::Uuid) -> Result<JobRecord, ApiError> {
    state
        .jobs
        .store()
        .get(id)
        .await
        .map_err(store_error)?
        .ok_or_else(|| ApiError::NotFound(format!("no job with id {id}")))
}

/// `202 Accepted` with `Location: /v1/jobs/{id}`, the job, and in `Retry-After` when it is
/// likely finished.
pub async fn accepted(state: &AppState, record: &JobRecord) -> Result<Response, ApiError> {
    tracing::info!(job = %record.id, kind = record.kind, "job accepted");
    let dto = JobDto::from(record);
    let location = HeaderValue::from_str(&dto.links.self_).map_err(|e| internal("location", e))?;
    let poll_after = capacity::poll_after(state, &record.kind).await;
    let mut response = (StatusCode::ACCEPTED, ApiJsonResponse(dto)).into_response();
    let headers = response.headers_mut();
    headers.insert(header::LOCATION, location);
    headers.insert(header::RETRY_AFTER, HeaderValue::from(poll_after));
    Ok(response)
}

/// Checks a submission with `check` and submits what it returns as a `kind` job (see
/// [`crate::api::usecase::submit::Submitter::submit_checked`]): `202 Accepted` as [`accepted`], or the problem.
///
/// The job fields of the body (`meta`: name, labels, notification) are checked first, the
/// notification's URL against `--webhook-allow`.
pub async fn submit_checked<T: serde::Serialize>(
    state: &AppState,
    kind: &'static str,
    headers: SubmissionHeaders,
    meta: JobMeta,
    check: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<Response, ApiError> {
    meta.check(&state.webhook_allow)?;
    let record = state
        .submitter()
        .submit_checked(kind, headers, meta, check)
        .await?;
    accepted(state, &record).await
}

/// [`submit_checked`] of a `check` that gives the input as the job stores it (JSON or a
/// document of another media type).
pub async fn submit_input(
    state: &AppState,
    kind: &'static str,
    headers: SubmissionHeaders,
    meta: JobMeta,
    check: impl FnOnce() -> Result<CheckedInput, ApiError> + Send + 'static,
) -> Result<Response, ApiError> {
    meta.check(&state.webhook_allow)?;
    let record = state
        .submitter()
        .submit_input(kind, headers, meta, check)
        .await?;
    accepted(state, &record).await
}

/// Jobs, newest first, filtered by kind, status and labels; pages by `offset` or by
/// `page_token` (each page's `next_page_token`).
#[utoipa::path(get, path = "/v1/jobs", tag = "jobs", params(JobQuery),
    responses((status = 200, description = "one page of jobs", body = JobListDto),
        problems::InvalidQuery, problems::StoreUnavailable, problems::Internal))]
pub async fn list_jobs(
    State(state): State<AppState>,
    ApiQuery(query): ApiQuery<JobQuery>,
) -> Result<ApiJsonResponse<JobListDto>, ApiError> {
    let offset = query.offset.unwrap_or(0);
    let limit = query.limit.unwrap_or(DEFAULT_PAGE);
    if !(1..=MAX_PAGE).contains(&limit) {
        return Err(ApiError::InvalidQuery(format!(
            "limit must be between 1 and {MAX_PAGE}, got {limit}"
        )));
    }
    if let Some(kind) = query.kind.as_deref()
        && !KIND_NAMES.contains(&kind)
    {
        return Err(ApiError::InvalidQuery(format!(
            "kind: unknown job kind '{}', give one of {}",
            kind.escape_debug(),
            KIND_NAMES.join(", ")
        )));
    }
    let labels = match query.label.as_deref() {
        Some(label) => parse_label_query(label).map_err(ApiError::InvalidQuery)?,
        None => Default::default(),
    };
    let after = match query.page_token.as_deref() {
        Some(_) if query.offset.is_some() => {
            return Err(ApiError::InvalidQuery(
                "page_token: give either page_token or offset, not both".to_owned(),
            ));
        }
        Some(token) => Some(parse_page_token(token).ok_or_else(|| {
            ApiError::InvalidQuery("page_token: not a next_page_token of this listing".to_owned())
        })?),
        None => None,
    };
    // One more than the page tells whether there is a page after it.
    let page = state
        .jobs
        .store()
        .list(JobFilter {
            kind: query.kind,
            status: query.status,
            labels,
            after,
            offset,
            limit: limit + 1,
        })
        .await
        .map_err(store_error)?;
    Ok(ApiJsonResponse(JobListDto::new(&page, offset, limit)))
}

/// A job's kind, status, progress, timestamps, error and links.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 200, description = "the job", body = JobDto),
        problems::JobNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn get_job(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<ApiJsonResponse<JobDto>, ApiError> {
    Ok(ApiJsonResponse(JobDto::from(&record(&state, id).await?)))
}

/// The stored result document of a succeeded job (its schema is that of the job's kind:
/// [`JobResultDto`]); a triangulation job's with the `fields` of its input (or of the
/// query), also as an Arrow IPC stream (`format=arrow` or by `Accept`) or one method's
/// points in another `format` (docs/api.md, Output formats).
#[utoipa::path(get, path = "/v1/jobs/{id}/result", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id"), ExportQuery),
    responses((status = 200, description = "the result JSON as stored, or a triangulation's \
               as an Arrow IPC stream (one record batch per method), or its points as a \
               download with `Content-Disposition: attachment`",
               content((JobResultDto = "application/json"),
                       (String = "application/vnd.apache.arrow.stream", example = arrow_example),
                       (String = "text/csv; charset=utf-8", example = csv_example),
                       (String = "application/x-ply", example = ply_example),
                       (String = "application/zip", example = zip_example))),
        problems::InvalidDownload, problems::NotAcceptableResult, problems::JobNotFound,
        problems::JobConflict, problems::StoreUnavailable, problems::Internal))]
pub async fn get_result(
    State(state): State<AppState>,
    JobId(id): JobId,
    ApiQuery(query): ApiQuery<ExportQuery>,
    headers: axum::http::HeaderMap,
) -> Result<Response, ApiError> {
    query.format_given()?;
    let job = record(&state, id).await?;
    if job.status != JobStatus::Succeeded {
        let why = match (&job.status, &job.error) {
            (JobStatus::Failed, Some(error)) => format!(": {error}"),
            _ => String::new(),
        };
        return Err(ApiError::Conflict(format!(
            "job {id} is {}{why}, it has no result",
            job.status
        )));
    }
    let triangulation = job.kind == TriangulationJob::NAME;
    let offered: &[Format] = if triangulation {
        &[Format::Json, Format::Arrow]
    } else {
        &[Format::Json]
    };
    let format = query.negotiate(&headers, offered)?;
    if format != Format::Json && !triangulation {
        return Err(ApiError::InvalidQuery(format!(
            "format: {} is for triangulation jobs, job {id} is a {} job: give format=json",
            format.id(),
            job.kind
        )));
    }
    if query.fields.is_some() && !triangulation {
        return Err(ApiError::InvalidQuery(format!(
            "fields: is for triangulation jobs, job {id} is a {} job",
            job.kind
        )));
    }
    let store = state.jobs.store();
    let result = store
        .result(id)
        .await
        .map_err(store_error)?
        .ok_or_else(|| internal("reading a result", format!("job {id} has no result file")))?;
    if !triangulation {
        return Ok(json_bytes(StatusCode::OK, result.bytes));
    }
    let stored = if result.is_json() {
        Format::Json
    } else {
        Format::Arrow
    };
    // The stored document as it is: an Arrow result holds the input's fields, a JSON result
    // every field (served as it is when the input chose none).
    let as_stored = format == stored
        && query.fields.is_none()
        && (format == Format::Json || query.method.is_none());
    let stem = format!("triangulation-{id}");
    if as_stored && stored == Format::Arrow {
        return Ok(download(Export {
            bytes: result.bytes,
            content_type: format.content_type(),
            filename: format!("{stem}.{}", format.extension()),
        }));
    }
    let input = store.input(id).await.map_err(store_error)?;
    let limits = state.limits;
    tokio::task::spawn_blocking(move || {
        if as_stored
            && !json_input_has_fields(&input).map_err(|e| internal("reading a job's input", e))?
        {
            return Ok(json_bytes(StatusCode::OK, result.bytes));
        }
        let mut request =
            read_request(&input, &limits).map_err(|e| internal("reading a job's input", e))?;
        request.options.fields = resolve(request.options.fields, query.fields.as_deref())?;
        let response = read_response(&result).map_err(|e| internal("reading a job's result", e))?;
        if format == Format::Json && request.options.fields.is_none() {
            // What a JSON job of the same request stores and serves.
            let bytes = to_sorted_json(&response).map_err(|e| internal("serialising", e))?;
            return Ok(json_bytes(StatusCode::OK, bytes));
        }
        let method = query.method.as_deref();
        let export = export(&request, &response, format, method, &limits, &stem)?;
        if format == Format::Json {
            return Ok(json_bytes(StatusCode::OK, export.bytes));
        }
        Ok(download(export))
    })
    .await
    .map_err(|e| internal("exporting a result", e))?
}

/// The figures of a job (empty until it succeeds).
#[utoipa::path(get, path = "/v1/jobs/{id}/figures", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 200, description = "names and links of the figures (SVG and PNG)", body = Vec<FigureLinkDto>),
        problems::JobNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn list_figures(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<ApiJsonResponse<Vec<FigureLinkDto>>, ApiError> {
    let job = record(&state, id).await?;
    Ok(ApiJsonResponse(
        job.figures
            .iter()
            .map(|name| FigureLinkDto {
                name: name.clone(),
                href: format!("/v1/jobs/{id}/figures/{name}.svg"),
                png_href: format!("/v1/jobs/{id}/figures/{name}.png"),
            })
            .collect(),
    ))
}

/// One figure of a job: `<name>.svg` as stored, or `<name>.png` rasterised from it (twice
/// the SVG's pixel size, with the font bundled in trilab).
#[utoipa::path(get, path = "/v1/jobs/{id}/figures/{file}", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id"),
           ("file" = String, Path, description = "`<name>.svg` or `<name>.png`, a name from the figure list")),
    responses((status = 200, description = "the figure", content(
                (String = "image/svg+xml", example = "<svg width=\"1240\" height=\"1024\" viewBox=\"0 0 1240 1024\" xmlns=\"http://www.w3.org/2000/svg\">...</svg>"),
                (String = "image/png", example = "(binary PNG image, twice the SVG's pixel size)"))),
        problems::FigureNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn get_figure(
    State(state): State<AppState>,
    JobId(id): JobId,
    params: axum::extract::RawPathParams,
) -> Result<Response, ApiError> {
    let file = params
        .iter()
        .find(|(name, _)| *name == "file")
        .map(|(_, value)| value.to_owned())
        .unwrap_or_default();
    record(&state, id).await?;
    let missing = || ApiError::NotFound(format!("job {id} has no figure '{file}'"));
    let (name, png) = match (file.strip_suffix(".svg"), file.strip_suffix(".png")) {
        (Some(name), _) => (name, false),
        (None, Some(name)) => (name, true),
        (None, None) => return Err(missing()),
    };
    let svg = state
        .jobs
        .store()
        .figure(id, name.to_owned())
        .await
        .map_err(store_error)?
        .ok_or_else(missing)?;
    if !png {
        return Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response());
    }
    let png = tokio::task::spawn_blocking(move || figure_png(&svg))
        .await
        .map_err(|e| internal("rasterising a figure", e))?
        .map_err(|e| internal("rasterising a figure", e))?;
    Ok(([(header::CONTENT_TYPE, "image/png")], png).into_response())
}

/// The job's report page: a self-contained HTML document (inline CSS and SVG, no script,
/// nothing loaded from elsewhere, readable without JavaScript) with the job's status and
/// timings, links to its JSON documents, each figure with its caption, the tables of its
/// result (statistics, failures, verdicts against a reference method) and its input.
/// Available in every status; the figures and tables appear once the job succeeded.
#[utoipa::path(get, path = "/v1/jobs/{id}/report", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 200, description = "the report page", body = String,
               content_type = "text/html; charset=utf-8",
               example = "<!DOCTYPE html>\n<html lang=\"en\">\n...\n</html>\n"),
        problems::JobNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn get_report(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Response, ApiError> {
    let job = record(&state, id).await?;
    let store = state.jobs.store();
    let input = store.input(id).await.map_err(store_error)?;
    let result = if job.status == JobStatus::Succeeded {
        store.result(id).await.map_err(store_error)?
    } else {
        None
    };
    let mut figures = Vec::new();
    for name in &job.figures {
        if let Some(svg) = store.figure(id, name.clone()).await.map_err(store_error)? {
            figures.push((name.clone(), svg));
        }
    }
    let limits = state.limits;
    let html = tokio::task::spawn_blocking(move || {
        let input =
            request_value(&input, &limits).map_err(|e| internal("reading a job's input", e))?;
        job_page(&job, &input, result.as_ref(), figures).map(|page| page.render())
    })
    .await
    .map_err(|e| internal("drawing a report page", e))??;
    Ok((
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CONTENT_SECURITY_POLICY, REPORT_CSP),
        ],
        html,
    )
        .into_response())
}

/// Server-sent events: a `progress` event with the job each time it changes, then one
/// `end` event with its final state.
#[utoipa::path(get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 200, description = "an event stream (the schema is that of one event)",
               content_type = "text/event-stream", body = crate::api::dto::job::JobEventDto,
               example = json!({"event": "progress", "data": "{\"id\":\"3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11\",\"kind\":\"experiment\",\"status\":\"running\",\"progress\":{\"done\":10,\"total\":100,\"fraction\":0.1,\"stage\":\"simulating\",\"estimated_finish_at\":\"2026-12-14T04:01:31Z\"},\"created_at\":\"2026-12-14T04:00:00Z\",\"started_at\":\"2026-12-14T04:00:01Z\",\"finished_at\":null,\"error\":null,\"figures\":[],\"attempts\":1,\"name\":null,\"labels\":{},\"request_id\":\"4b1f0c9e-2d7a-4c55-8a0e-6f1d2c3b4a59\",\"notify\":null,\"links\":{\"self\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11\",\"result\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/result\",\"figures\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/figures\",\"events\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/events\",\"cancel\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/cancel\",\"input\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/input\",\"rerun\":\"/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/rerun\"}}"})),
        problems::JobNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn job_events(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let current = record(&state, id).await?;
    let updates = state.jobs.subscribe(&current);
    let store = std::sync::Arc::clone(state.jobs.store());
    // If the live stream closes before showing the final state, read it from the store.
    let last = futures::stream::once(async move { store.get(id).await.ok().flatten() })
        .filter_map(futures::future::ready);
    let stream: futures::stream::BoxStream<'static, JobRecord> = match updates {
        Some(receiver) => tokio_stream::wrappers::WatchStream::new(receiver)
            .chain(last)
            .boxed(),
        None => futures::stream::iter([current]).boxed(),
    };
    let events = stream.map(|record| {
        let finished = record.status.is_finished();
        let name = if finished { "end" } else { "progress" };
        let data = serde_json::to_string(&JobDto::from(&record)).unwrap_or_default();
        (finished, Event::default().event(name).data(data))
    });
    // Stop right after the first `end` event.
    let events = futures::stream::unfold((events, false), |(mut events, done)| async move {
        if done {
            return None;
        }
        let (finished, event) = events.next().await?;
        Some((Ok(event), (events, finished)))
    });
    Ok(Sse::new(events).keep_alive(KeepAlive::new().interval(Duration::from_secs(15))))
}

/// Cancels a queued job at once or asks a running one to stop (`202`, poll the job).
#[utoipa::path(post, path = "/v1/jobs/{id}/cancel", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 202, description = "cancelled, or asked to stop", body = JobDto),
        problems::Unauthorized, problems::JobNotFound, problems::JobConflict,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn cancel_job(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Response, ApiError> {
    let record = state.jobs.cancel(id).await.map_err(queue_error)?;
    Ok((StatusCode::ACCEPTED, ApiJsonResponse(JobDto::from(&record))).into_response())
}

/// Deletes a finished job and its stored files.
#[utoipa::path(delete, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = uuid::Uuid, Path, description = "job id")),
    responses((status = 204, description = "deleted"),
        problems::Unauthorized, problems::JobNotFound, problems::JobConflict,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn delete_job(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<StatusCode, ApiError> {
    state.jobs.delete(id).await.map_err(queue_error)?;
    Ok(StatusCode::NO_CONTENT)
}
