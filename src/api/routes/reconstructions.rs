//! `POST /v1/reconstructions`: calibrated structure from motion, as a job.

use axum::extract::State;

use super::jobs::submit_checked;
use crate::api::config::Limits;
use crate::api::dto::job_meta::CarriesJobMeta;
use crate::api::dto::reconstruction::ReconstructionRequest;
use crate::api::error::ApiError;
use crate::api::extract::ApiJson;
use crate::api::kinds::reconstruction::ReconstructionJob;
use crate::api::problems;
use crate::api::state::AppState;
use crate::api::submission_headers::SubmissionHeaders;

/// Estimates the camera poses from the tracks (relative poses of every pair sharing enough
/// tracks, then rotation and translation averaging), triangulates every track with every
/// method, and evaluates against the ground truth when given: `202 Accepted`,
/// `Location: /v1/jobs/{id}`; the job's result is a `ReconstructionResultDto`.
///
/// The job's progress counts the pipeline's steps: one per camera pair, one for the
/// viewing graph, and per method one for its triangulation and, with ground-truth points,
/// one for its evaluation. With ground-truth points the job has the figures
/// `point_errors` (statistics of each method's aligned point errors) and
/// `point_error_quantiles`.
#[utoipa::path(post, path = "/v1/reconstructions", tag = "reconstruction",
    request_body = ReconstructionRequest,
    params(("Idempotency-Key" = Option<String>, Header, min_length = 1, max_length = 255,
        pattern = r"^[!-~]([ -~]*[!-~])?$",
        description = "a key of the client's choosing (draft-ietf-httpapi-idempotency-key-header), \
        as is or as a quoted string: the same key with the same body within the retention \
        (`--idempotency-retention`, default 24 h) answers with the job of the first request")),
    responses((status = 202, description = "job accepted", body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id}"))),
        problems::ReconstructionSubmission, problems::Unauthorized,
        problems::QueueFull, problems::InsufficientStorage,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn submit_reconstruction(
    State(state): State<AppState>,
    headers: SubmissionHeaders,
    ApiJson(mut request): ApiJson<ReconstructionRequest>,
) -> Result<axum::response::Response, ApiError> {
    let limits = state.limits;
    let meta = request.take_meta();
    submit_checked(&state, ReconstructionJob::NAME, headers, meta, move || {
        check_reconstruction(limits, request)
    })
    .await
}

/// What a reconstruction job's submission checks (a new one or a rerun); the request is
/// the job's input.
pub(super) fn check_reconstruction(
    limits: Limits,
    request: ReconstructionRequest,
) -> Result<ReconstructionRequest, ApiError> {
    ReconstructionJob { limits }
        .validate(&request)
        .map(|()| request)
}
