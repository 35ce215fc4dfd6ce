//! `POST /v1/triangulate`: synchronous triangulation.

use axum::extract::State;
use axum::http::StatusCode;
use axum::response::Response;

use crate::api::dto::triangulate::{TriangulateRequest, TriangulateResponse};
use crate::api::dto::triangulate_json::to_json;
use crate::api::error::{ApiError, internal};
use crate::api::extract::{ApiJson, json_bytes};
use crate::api::kinds::triangulation::TriangulationJob;
use crate::api::problems;
use crate::api::routes::jobs::submit_checked;
use crate::api::state::AppState;
use crate::api::usecase::triangulate::triangulate as run;
use crate::triangulation::PARALLEL_THRESHOLD;

/// Triangulates every point with every requested method and reports per-view diagnostics.
///
/// Large requests are computed and serialised on the blocking pool (rayon inside), so the
/// runtime keeps answering other requests meanwhile.
#[utoipa::path(post, path = "/v1/triangulate", tag = "triangulation",
    request_body = TriangulateRequest,
    responses((status = 200, description = "one result per method", body = TriangulateResponse),
        problems::RejectedBody, problems::InvalidTriangulation, problems::Unauthorized,
        problems::Internal),
    security((), ("bearer" = [])))]
pub async fn triangulate(
    State(state): State<AppState>,
    ApiJson(request): ApiJson<TriangulateRequest>,
) -> Result<Response, ApiError> {
    let limits = state.limits;
    let respond =
        move |request: &TriangulateRequest| -> Result<(TriangulateResponse, Vec<u8>), ApiError> {
            let response = run(request, &limits)?;
            let bytes = to_json(&response).map_err(|e| internal("serialising", e))?;
            Ok((response, bytes))
        };
    let work = request.points.len() * request.methods.len().max(1);
    if work < PARALLEL_THRESHOLD {
        let (_, bytes) = respond(&request)?;
        return Ok(json_bytes(StatusCode::OK, bytes));
    }
    tokio::task::spawn_blocking(move || {
        let (response, bytes) = respond(&request)?;
        // Freeing a large request and response takes a while: not on the response's path.
        rayon::spawn(move || drop((request, response)));
        Ok(json_bytes(StatusCode::OK, bytes))
    })
    .await
    .map_err(|e| internal("triangulating a request", e))?
}

/// Submits the same body as `POST /v1/triangulate` as a job, for batches too large to wait
/// for: `202 Accepted` and `Location: /v1/jobs/{id}`; the result is the same document.
#[utoipa::path(post, path = "/v1/triangulations", tag = "triangulation",
    request_body = TriangulateRequest,
    responses((status = 202, description = "job accepted", body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id}"))),
        problems::RejectedBody, problems::InvalidTriangulation, problems::Unauthorized,
        problems::QueueFull, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn submit_triangulation(
    State(state): State<AppState>,
    ApiJson(request): ApiJson<TriangulateRequest>,
) -> Result<axum::response::Response, ApiError> {
    let kind = TriangulationJob {
        limits: state.limits,
    };
    submit_checked(&state, TriangulationJob::NAME, move || {
        kind.validate(&request).map(|()| request)
    })
    .await
}
