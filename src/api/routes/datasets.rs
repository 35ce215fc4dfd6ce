//! `/v1/datasets`: the real datasets bundled with trilab.

use axum::extract::RawPathParams;
use axum::extract::rejection::RawPathParamsRejection;

use crate::api::dto::dataset::{DatasetDto, DatasetSummaryDto};
use crate::api::error::{ApiError, internal};
use crate::api::extract::ApiJsonResponse;
use crate::api::problems;
use crate::datasets::{DatasetError, bundled, bundled_ids};

fn dataset(id: &str) -> Result<&'static crate::datasets::Dataset, ApiError> {
    bundled(id).map_err(|error| match error {
        DatasetError::Unknown(id) => {
            ApiError::NotFound(format!("no dataset with id '{id}' (see GET /v1/datasets)"))
        }
        other => internal("loading a bundled dataset", other),
    })
}

/// Every bundled dataset: id, name, citation, view and track counts.
#[utoipa::path(get, path = "/v1/datasets", tag = "datasets",
    responses((status = 200, description = "the bundled datasets", body = Vec<DatasetSummaryDto>),
        problems::Internal))]
pub async fn list_datasets() -> Result<ApiJsonResponse<Vec<DatasetSummaryDto>>, ApiError> {
    let datasets = bundled_ids()
        .into_iter()
        .map(|id| dataset(id).map(DatasetSummaryDto::from))
        .collect::<Result<_, _>>()?;
    Ok(ApiJsonResponse(datasets))
}

/// One bundled dataset: description, citation, ground-truth views, track counts, provenance.
#[utoipa::path(get, path = "/v1/datasets/{id}", tag = "datasets",
    params(("id" = String, Path, description = "dataset id (see GET /v1/datasets)")),
    responses((status = 200, description = "the dataset", body = DatasetDto),
        problems::DatasetNotFound, problems::Internal))]
pub async fn get_dataset(
    params: Result<RawPathParams, RawPathParamsRejection>,
) -> Result<ApiJsonResponse<DatasetDto>, ApiError> {
    let params = params.map_err(|_| ApiError::NotFound("no such dataset".to_owned()))?;
    let id = params
        .iter()
        .find(|(name, _)| *name == "id")
        .map(|(_, value)| value.to_owned())
        .unwrap_or_default();
    Ok(ApiJsonResponse(DatasetDto::from(dataset(&id)?)))
}
