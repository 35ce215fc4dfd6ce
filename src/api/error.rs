//! The one error type of the HTTP API, rendered as RFC 9457 `application/problem+json`.
//!
//! Every failure goes through [`ApiError`]: handler errors, extractor rejections (see
//! [`super::extract`]), unknown routes (404) and methods (405). A 5xx shows a generic
//! detail; its cause is logged once by the handler that produced it.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// An RFC 9457 problem document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "/problems/invalid-camera",
    "title": "invalid camera",
    "status": 422,
    "detail": "not a rotation: det = -1.000",
    "pointer": "/cameras/1/rotation"
}))]
pub struct Problem {
    /// A URI reference naming the problem type, e.g. `/problems/invalid-camera`.
    #[serde(rename = "type")]
    pub problem_type: String,
    /// Short, human-readable summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong in this occurrence, lowercase, without a trailing period.
    pub detail: String,
    /// JSON pointer (RFC 6901) to the offending field of the request body, when there is one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub pointer: Option<String>,
    /// The request header the problem is about, when there is one (e.g. `Idempotency-Key`).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub header: Option<String>,
}

/// Every way a request can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The body is not JSON (syntax error, truncated).
    #[error("malformed json: {0}")]
    MalformedJson(String),
    /// The body is not an Arrow IPC stream (truncated, corrupt, not arrow).
    #[error("malformed arrow stream: {0}")]
    MalformedArrow(String),
    /// A field is missing, has the wrong type or an invalid value.
    #[error("{pointer}: {reason}")]
    Invalid {
        kind: InvalidKind,
        pointer: String,
        reason: String,
    },
    /// A `multipart/form-data` body that does not parse.
    #[error("malformed multipart body: {0}")]
    MalformedMultipart(String),
    /// An uploaded COLMAP model that cannot be read; the message names the file and the
    /// byte offset or line.
    #[error("{0}")]
    InvalidColmapModel(String),
    /// The query string does not parse.
    #[error("invalid query: {0}")]
    InvalidQuery(String),
    /// A request header has an invalid value.
    #[error("{header}: {reason}")]
    InvalidHeader {
        header: &'static str,
        reason: String,
    },
    /// The `Idempotency-Key` of a submission was given before with another body.
    #[error(
        "{header} was used for a request with another body within its retention of {retention_s} s: send a new key for a new request"
    )]
    IdempotencyKeyReused {
        header: &'static str,
        retention_s: u64,
    },
    /// The job of an earlier request with the same `Idempotency-Key` is being stored.
    #[error(
        "a request with the same {header} is still being processed, retry in {retry_after_s} s"
    )]
    IdempotencyConflict {
        header: &'static str,
        retry_after_s: u64,
    },
    #[error("missing or wrong bearer token")]
    Unauthorized,
    #[error("{0}")]
    NotFound(String),
    #[error("method {0} is not allowed on this path")]
    MethodNotAllowed(String),
    #[error("{0}")]
    Conflict(String),
    #[error("request body exceeds the limit of {limit} bytes")]
    PayloadTooLarge { limit: usize },
    #[error("content type must be application/json")]
    UnsupportedMediaType,
    #[error("content type must be multipart/form-data")]
    NotMultipart,
    /// A body in none of the media types a route reads (the list).
    #[error("content type must be {0}")]
    UnsupportedBodyType(&'static str),
    /// An `Accept` that excludes every media type the route can answer in (the list).
    #[error("accept: the response can be {0} only")]
    NotAcceptable(String),
    /// A `Content-Encoding` the server does not decode.
    #[error("content-encoding: '{0}' is not supported, give gzip, br, zstd or identity")]
    UnsupportedContentEncoding(String),
    /// A body that is not valid in its declared `Content-Encoding`.
    #[error("content-encoding: the body is not valid {coding}: {cause}")]
    InvalidContentEncoding { coding: &'static str, cause: String },
    /// A token was given but lacks the scope the request needs.
    #[error("the token lacks the '{0}' scope")]
    Forbidden(&'static str),
    #[error("the job queue is full ({queued} jobs waiting), retry in {retry_after_s} s")]
    QueueFull { queued: usize, retry_after_s: u64 },
    /// Concurrent `POST /v1/triangulate` requests hold the budget of points in flight.
    #[error(
        "{points} points would exceed the budget of {budget} points in flight, retry in {retry_after_s} s"
    )]
    Overloaded {
        points: usize,
        budget: usize,
        retry_after_s: u64,
    },
    /// A `POST /v1/triangulate` request still computing when its time budget ran out.
    #[error(
        "the request was not computed within its time budget of {budget_s} s (the server may be busy): retry later or submit it as a job (POST /v1/triangulations)"
    )]
    TimeBudgetExceeded { budget_s: f64, retry_after_s: u64 },
    /// The request body did not arrive within the body read timeout.
    #[error("the request body did not arrive within {seconds} s")]
    RequestTimeout { seconds: f64 },
    /// A bug or an I/O failure; the cause is logged, never shown.
    #[error("internal server error")]
    Internal,
    /// The store (data directory or database) cannot be written.
    #[error("{0}")]
    Unavailable(String),
    /// The store cannot be reached (the database is down); nothing was done.
    #[error("the job store is unavailable, retry in {retry_after_s} s")]
    StoreUnavailable { retry_after_s: u64 },
    /// The store has no space left for what the request would store (`ENOSPC`, `EDQUOT`, a
    /// database out of disk); nothing was stored.
    #[error("{what} could not be stored: the job store is full, retry in {retry_after_s} s")]
    InsufficientStorage {
        what: &'static str,
        retry_after_s: u64,
    },
}

/// What sort of semantic error a 422 is; gives the problem `type` and `title`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InvalidKind {
    /// The JSON does not match the schema (missing field, wrong type).
    Schema,
    Camera,
    Observation,
    Method,
    Limit,
    Spec,
    Dataset,
}

impl InvalidKind {
    fn slug(self) -> (&'static str, &'static str) {
        match self {
            InvalidKind::Schema => ("invalid-body", "request body does not match the schema"),
            InvalidKind::Camera => ("invalid-camera", "invalid camera"),
            InvalidKind::Observation => ("invalid-observation", "invalid observation"),
            InvalidKind::Method => ("invalid-method", "invalid method"),
            InvalidKind::Limit => ("limit-exceeded", "request exceeds a configured limit"),
            InvalidKind::Spec => ("invalid-spec", "invalid specification"),
            InvalidKind::Dataset => ("invalid-dataset", "invalid dataset"),
        }
    }
}

impl ApiError {
    /// A 422 for the field at `pointer`.
    pub fn invalid(kind: InvalidKind, pointer: impl Into<String>, reason: impl ToString) -> Self {
        ApiError::Invalid {
            kind,
            pointer: pointer.into(),
            reason: reason.to_string(),
        }
    }

    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::MalformedJson(_)
            | ApiError::MalformedArrow(_)
            | ApiError::MalformedMultipart(_)
            | ApiError::InvalidQuery(_)
            | ApiError::InvalidContentEncoding { .. }
            | ApiError::InvalidHeader { .. } => StatusCode::BAD_REQUEST,
            ApiError::Invalid { .. }
            | ApiError::InvalidColmapModel(_)
            | ApiError::IdempotencyKeyReused { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::Unauthorized => StatusCode::UNAUTHORIZED,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::MethodNotAllowed(_) => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::Conflict(_) | ApiError::IdempotencyConflict { .. } => StatusCode::CONFLICT,
            ApiError::PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::UnsupportedMediaType
            | ApiError::NotMultipart
            | ApiError::UnsupportedBodyType(_)
            | ApiError::UnsupportedContentEncoding(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::NotAcceptable(_) => StatusCode::NOT_ACCEPTABLE,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::QueueFull { .. } => StatusCode::TOO_MANY_REQUESTS,
            ApiError::Internal => StatusCode::INTERNAL_SERVER_ERROR,
            ApiError::Unavailable(_)
            | ApiError::Overloaded { .. }
            | ApiError::TimeBudgetExceeded { .. }
            | ApiError::StoreUnavailable { .. } => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::RequestTimeout { .. } => StatusCode::REQUEST_TIMEOUT,
            ApiError::InsufficientStorage { .. } => StatusCode::INSUFFICIENT_STORAGE,
        }
    }

    /// The problem document of this error.
    pub fn problem(&self) -> Problem {
        let (slug, title) = match self {
            ApiError::MalformedJson(_) => ("malformed-json", "malformed json"),
            ApiError::MalformedArrow(_) => ("malformed-arrow", "malformed arrow stream"),
            ApiError::NotAcceptable(_) => ("not-acceptable", "not acceptable"),
            ApiError::MalformedMultipart(_) => ("malformed-multipart", "malformed multipart body"),
            ApiError::Invalid { kind, .. } => kind.slug(),
            ApiError::InvalidColmapModel(_) => ("invalid-colmap-model", "invalid colmap model"),
            ApiError::InvalidQuery(_) => ("invalid-query", "invalid query"),
            ApiError::InvalidHeader { .. } => ("invalid-header", "invalid header"),
            ApiError::IdempotencyKeyReused { .. } => {
                ("idempotency-key-reused", "idempotency key reused")
            }
            ApiError::IdempotencyConflict { .. } => ("idempotency-conflict", "request in progress"),
            ApiError::Unauthorized => ("unauthorized", "unauthorized"),
            ApiError::NotFound(_) => ("not-found", "not found"),
            ApiError::MethodNotAllowed(_) => ("method-not-allowed", "method not allowed"),
            ApiError::Conflict(_) => ("conflict", "conflict"),
            ApiError::PayloadTooLarge { .. } => ("payload-too-large", "payload too large"),
            ApiError::UnsupportedMediaType
            | ApiError::NotMultipart
            | ApiError::UnsupportedBodyType(_) => {
                ("unsupported-media-type", "unsupported media type")
            }
            ApiError::UnsupportedContentEncoding(_) => (
                "unsupported-content-encoding",
                "unsupported content encoding",
            ),
            ApiError::InvalidContentEncoding { .. } => {
                ("invalid-content-encoding", "invalid content encoding")
            }
            ApiError::Forbidden(_) => ("forbidden", "forbidden"),
            ApiError::QueueFull { .. } => ("queue-full", "too many requests"),
            ApiError::Internal => ("internal", "internal server error"),
            ApiError::Unavailable(_) | ApiError::StoreUnavailable { .. } => {
                ("unavailable", "service unavailable")
            }
            ApiError::Overloaded { .. } => ("overloaded", "service overloaded"),
            ApiError::TimeBudgetExceeded { .. } => ("time-budget-exceeded", "time budget exceeded"),
            ApiError::RequestTimeout { .. } => ("request-timeout", "request timeout"),
            ApiError::InsufficientStorage { .. } => {
                ("insufficient-storage", "insufficient storage")
            }
        };
        let (detail, pointer) = match self {
            ApiError::Invalid {
                pointer, reason, ..
            } => (reason.clone(), Some(pointer.clone())),
            other => (other.to_string(), None),
        };
        let header = match self {
            ApiError::InvalidHeader { header, .. }
            | ApiError::IdempotencyKeyReused { header, .. }
            | ApiError::IdempotencyConflict { header, .. } => Some((*header).to_owned()),
            _ => None,
        };
        Problem {
            problem_type: format!("/problems/{slug}"),
            title: title.to_owned(),
            status: self.status().as_u16(),
            detail,
            pointer,
            header,
        }
    }
}

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        match &self {
            ApiError::QueueFull { retry_after_s, .. }
            | ApiError::Overloaded { retry_after_s, .. }
            | ApiError::TimeBudgetExceeded { retry_after_s, .. }
            | ApiError::InsufficientStorage { retry_after_s, .. }
            | ApiError::IdempotencyConflict { retry_after_s, .. }
            | ApiError::StoreUnavailable { retry_after_s } => {
                headers.insert(header::RETRY_AFTER, HeaderValue::from(*retry_after_s));
            }
            ApiError::RequestTimeout { .. } => {
                headers.insert(header::CONNECTION, HeaderValue::from_static("close"));
            }
            ApiError::Unauthorized => {
                headers.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            }
            _ => {}
        }
        response
    }
}

/// Logs the cause of an internal failure once and returns the generic 500.
pub fn internal(context: &str, cause: impl std::fmt::Display) -> ApiError {
    tracing::error!(%cause, "{context}");
    ApiError::Internal
}

/// Fallback for unknown paths.
pub async fn not_found(uri: axum::http::Uri) -> ApiError {
    ApiError::NotFound(format!("no route for {}", uri.path()))
}

/// Fallback for a known path with a method it does not serve.
pub async fn method_not_allowed(method: axum::http::Method) -> ApiError {
    ApiError::MethodNotAllowed(method.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_errors_carry_the_pointer_and_reason_separately() {
        let error = ApiError::invalid(
            InvalidKind::Camera,
            "/cameras/1/rotation",
            "not a rotation: det = -1.000",
        );
        let problem = error.problem();
        assert_eq!(problem.status, 422);
        assert_eq!(problem.problem_type, "/problems/invalid-camera");
        assert_eq!(problem.pointer.as_deref(), Some("/cameras/1/rotation"));
        assert_eq!(
            error.to_string(),
            "/cameras/1/rotation: not a rotation: det = -1.000"
        );
    }

    #[test]
    fn a_full_store_is_507_with_retry_after() {
        let error = ApiError::InsufficientStorage {
            what: "the job",
            retry_after_s: 10,
        };
        let problem = error.problem();
        assert_eq!(
            (problem.status, problem.problem_type.as_str()),
            (507, "/problems/insufficient-storage")
        );
        assert_eq!(
            problem.detail,
            "the job could not be stored: the job store is full, retry in 10 s"
        );
        let response = error.into_response();
        assert_eq!(response.headers()[header::RETRY_AFTER], "10");
    }

    #[test]
    fn internal_errors_show_no_cause() {
        let problem = internal("writing a job", "disk on fire").problem();
        assert_eq!(
            (problem.status, problem.detail.as_str()),
            (500, "internal server error")
        );
    }
}
