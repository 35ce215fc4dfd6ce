//! The headers of a job submission: its `Idempotency-Key` and the request's id (kept with
//! the job, so that the worker's log lines name the request that submitted it).

use axum::extract::FromRequestParts;
use axum::http::request::Parts;

use super::error::ApiError;
use super::idempotency_key::IdempotencyKeyHeader;
use super::request_context::RequestId;

/// See the module documentation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubmissionHeaders {
    pub key: Option<String>,
    pub request_id: Option<String>,
}

impl<S: Send + Sync> FromRequestParts<S> for SubmissionHeaders {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let IdempotencyKeyHeader(key) =
            IdempotencyKeyHeader::from_request_parts(parts, state).await?;
        let request_id = parts.extensions.get::<RequestId>().map(|id| id.0.clone());
        Ok(Self { key, request_id })
    }
}
