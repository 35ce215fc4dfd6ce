//! The body limit applied to what a request declares: a `Content-Length` above
//! `--max-body-bytes` is a 413 before a byte of the body is read.
//!
//! axum's `DefaultBodyLimit` only stops reading once the limit is crossed, so a client that
//! announces gigabytes and sends nothing would hold the connection until it gave up.

use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// Answers 413 to a request whose `Content-Length` exceeds `limit` bytes, without reading
/// its body; hyper then closes the connection instead of draining it.
pub async fn reject_declared_oversize(
    State(limit): State<usize>,
    request: Request,
    next: Next,
) -> Response {
    let declared = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    if declared.is_some_and(|length| length > limit as u64) {
        return ApiError::PayloadTooLarge { limit }.into_response();
    }
    next.run(request).await
}
