//! `GET /v1/methods`.

use crate::api::dto::method::MethodInfoDto;
use crate::api::extract::ApiJsonResponse;
use crate::api::problems;
use crate::triangulation::Method;

/// Every triangulation method with its id, name, cost, views and reference.
#[utoipa::path(get, path = "/v1/methods", tag = "triangulation",
    responses((status = 200, description = "the methods, in listing order", body = Vec<MethodInfoDto>),
        problems::Internal))]
pub async fn list_methods() -> ApiJsonResponse<Vec<MethodInfoDto>> {
    ApiJsonResponse(Method::ALL.iter().map(|&m| m.into()).collect())
}
