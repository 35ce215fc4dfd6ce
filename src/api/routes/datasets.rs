//! `/v1/datasets`: the real datasets, bundled with trilab or uploaded.

use axum::extract::rejection::RawPathParamsRejection;
use axum::extract::{RawPathParams, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::api::dto::dataset::{DatasetDto, DatasetSummaryDto, DatasetUploadDto};
use crate::api::error::{ApiError, internal};
use crate::api::extract::{ApiJson, ApiJsonResponse};
use crate::api::problems;
use crate::api::state::AppState;

/// The `{id}` of the path (anything else names no dataset).
fn dataset_id(params: Result<RawPathParams, RawPathParamsRejection>) -> Result<String, ApiError> {
    let params = params.map_err(|_| ApiError::NotFound("no such dataset".to_owned()))?;
    Ok(params
        .iter()
        .find(|(name, _)| *name == "id")
        .map(|(_, value)| value.to_owned())
        .unwrap_or_default())
}

/// Every dataset, bundled then uploaded: id, origin, name, citation, view and track counts.
#[utoipa::path(get, path = "/v1/datasets", tag = "datasets",
    responses((status = 200, description = "the bundled datasets, then the uploaded ones by id",
               body = Vec<DatasetSummaryDto>),
        problems::StoreUnavailable, problems::Internal))]
pub async fn list_datasets(
    State(state): State<AppState>,
) -> Result<ApiJsonResponse<Vec<DatasetSummaryDto>>, ApiError> {
    Ok(ApiJsonResponse(state.datasets.list().await?))
}

/// One dataset: description, citation, ground-truth views, track counts, provenance.
#[utoipa::path(get, path = "/v1/datasets/{id}", tag = "datasets",
    params(("id" = String, Path, description = "dataset id (see GET /v1/datasets)")),
    responses((status = 200, description = "the dataset", body = DatasetDto),
        problems::DatasetNotFound, problems::StoreUnavailable, problems::Internal))]
pub async fn get_dataset(
    State(state): State<AppState>,
    params: Result<RawPathParams, RawPathParamsRejection>,
) -> Result<ApiJsonResponse<DatasetDto>, ApiError> {
    let id = dataset_id(params)?;
    Ok(ApiJsonResponse(state.datasets.describe(&id).await?))
}

/// Uploads a dataset built by `trilab dataset build` (its `dataset.json` and `tracks.json`):
/// `201 Created`, `Location: /v1/datasets/{id}`, the dataset as `GET` shows it. A
/// `real_reconstruction` sweep may then name it.
#[utoipa::path(post, path = "/v1/datasets", tag = "datasets",
    request_body = DatasetUploadDto,
    responses((status = 201, description = "the dataset is stored", body = DatasetDto,
               headers(("Location" = String, description = "/v1/datasets/{id}"))),
        problems::RejectedBody, problems::InvalidDataset, problems::DatasetExists,
        problems::Unauthorized, problems::InsufficientStorage, problems::StoreUnavailable,
        problems::Internal),
    security((), ("bearer" = [])))]
pub async fn upload_dataset(
    State(state): State<AppState>,
    ApiJson(upload): ApiJson<DatasetUploadDto>,
) -> Result<Response, ApiError> {
    let dataset = state.datasets.upload(upload).await?;
    let location = HeaderValue::from_str(&format!("/v1/datasets/{}", dataset.id))
        .map_err(|e| internal("location", e))?;
    let mut response = (StatusCode::CREATED, ApiJsonResponse(dataset)).into_response();
    response.headers_mut().insert(header::LOCATION, location);
    Ok(response)
}

/// Deletes an uploaded dataset: `204 No Content`. A bundled dataset cannot be deleted
/// (409). A job naming the dataset that has not finished fails when it next reads it.
#[utoipa::path(delete, path = "/v1/datasets/{id}", tag = "datasets",
    params(("id" = String, Path, description = "dataset id (see GET /v1/datasets)")),
    responses((status = 204, description = "the dataset is deleted"),
        problems::DatasetNotFound, problems::BundledDataset, problems::Unauthorized,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn delete_dataset(
    State(state): State<AppState>,
    params: Result<RawPathParams, RawPathParamsRejection>,
) -> Result<StatusCode, ApiError> {
    let id = dataset_id(params)?;
    state.datasets.delete(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}
