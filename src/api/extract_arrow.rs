//! The body of a triangulation (`POST /v1/triangulate`, `POST /v1/triangulations`): JSON
//! ([`ApiJson`]) or an Arrow IPC stream ([`crate::api::dto::arrow_request`]), by its
//! `Content-Type`.

use axum::extract::{FromRequest, Request};
use axum::http::header;

use super::dto::arrow_request::request_from_arrow;
use super::dto::triangulate::TriangulateRequest;
use super::error::{ApiError, internal};
use super::extract::{ApiJson, BLOCKING_PARSE_BYTES, is_json, read_body};
use super::state::AppState;
use crate::io::arrow::ARROW_STREAM;

/// The media types a triangulation body may have, as the 415 lists them.
const BODY_TYPES: &str = "application/json or application/vnd.apache.arrow.stream";

/// A triangulation request, from a JSON or an Arrow body (`true` for an Arrow one).
#[derive(Debug, Clone)]
pub struct TriangulateBody(pub TriangulateRequest, pub bool);

impl FromRequest<AppState> for TriangulateBody {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &AppState) -> Result<Self, Self::Rejection> {
        if is_json(request.headers()) {
            let ApiJson(body) = ApiJson::<TriangulateRequest>::from_request(request, state).await?;
            return Ok(Self(body, false));
        }
        if !is_arrow(request.headers()) {
            return Err(ApiError::UnsupportedBodyType(BODY_TYPES));
        }
        let limits = state.limits;
        let bytes = read_body(request, state).await?;
        if bytes.len() > BLOCKING_PARSE_BYTES {
            tokio::task::spawn_blocking(move || request_from_arrow(&bytes, &limits))
                .await
                .map_err(|e| internal("reading an arrow body", e))?
                .map(|request| Self(request, true))
        } else {
            request_from_arrow(&bytes, &limits).map(|request| Self(request, true))
        }
    }
}

fn is_arrow(headers: &axum::http::HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|essence| essence.trim().eq_ignore_ascii_case(ARROW_STREAM))
}
