//! `POST /v1/reconstructions`: calibrated structure from motion, as a job.

use axum::extract::State;

use super::jobs::submit;
use crate::api::dto::reconstruction::ReconstructionRequest;
use crate::api::error::{ApiError, internal};
use crate::api::extract::ApiJson;
use crate::api::kinds::reconstruction::ReconstructionJob;
use crate::api::state::AppState;

/// Estimates the camera poses from the tracks (relative poses of every pair sharing enough
/// tracks, then rotation and translation averaging), triangulates every track with every
/// method, and evaluates against the ground truth when given: `202 Accepted`,
/// `Location: /v1/jobs/{id}`; the job's result is a `ReconstructionResultDto`.
#[utoipa::path(post, path = "/v1/reconstructions", tag = "reconstruction",
    request_body = ReconstructionRequest,
    responses((status = 202, description = "job accepted", body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id}")))))]
pub async fn submit_reconstruction(
    State(state): State<AppState>,
    ApiJson(request): ApiJson<ReconstructionRequest>,
) -> Result<axum::response::Response, ApiError> {
    let kind = ReconstructionJob {
        limits: state.limits,
    };
    let input = tokio::task::spawn_blocking(move || {
        kind.validate(&request)?;
        serde_json::to_value(&request).map_err(|e| internal("storing a request", e))
    })
    .await
    .map_err(|e| internal("validating a request", e))??;
    submit(&state, ReconstructionJob::NAME, input).await
}
