//! The JSON body extractor: every rejection becomes an [`ApiError`] with a JSON pointer.
//!
//! axum's `Json` reports data errors as text; this one parses with `serde_path_to_error` so
//! that a wrong field is named by its RFC 6901 pointer (`/cameras/1/rotation`). Bodies
//! above [`BLOCKING_PARSE_BYTES`] are parsed on the blocking pool so large requests do not
//! stall the async runtime, their large arrays in parallel ([`JsonBody::parse_large`]).

use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, Request};
use axum::http::header;
use serde::de::DeserializeOwned;

use super::encoding::RequestCoding;
use super::error::{ApiError, InvalidKind, internal};

/// Bodies larger than this are deserialised on tokio's blocking pool.
pub const BLOCKING_PARSE_BYTES: usize = 256 * 1024;

/// A JSON request body of type `T`.
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

/// A request body type; one with a large array field parses it in parallel.
pub trait JsonBody: DeserializeOwned + Send + 'static {
    /// Parses a large valid body faster than [`parse`] (see
    /// [`super::split_json::parse_split`]); `None` leaves the body to [`parse`], which
    /// reports its errors.
    fn parse_large(_bytes: &[u8]) -> Option<Self> {
        None
    }
}

impl<S, T> FromRequest<S> for ApiJson<T>
where
    S: Send + Sync,
    T: JsonBody,
{
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !is_json(request.headers()) {
            return Err(ApiError::UnsupportedMediaType);
        }
        let bytes = read_body(request, state).await?;
        if bytes.len() > BLOCKING_PARSE_BYTES {
            tokio::task::spawn_blocking(move || {
                T::parse_large(&bytes).map_or_else(|| parse(&bytes), Ok)
            })
            .await
            .map_err(|e| internal("parsing a request body", e))?
            .map(ApiJson)
        } else {
            parse(&bytes).map(ApiJson)
        }
    }
}

/// An optional JSON body, parsed as a document: `None` for an empty body (whatever its
/// content type), else the rejections of [`ApiJson`].
#[derive(Debug, Clone)]
pub struct OptionalJson(pub Option<serde_json::Value>);

impl<S> FromRequest<S> for OptionalJson
where
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &S) -> Result<Self, Self::Rejection> {
        let json = is_json(request.headers());
        let bytes = read_body(request, state).await?;
        if bytes.is_empty() {
            return Ok(Self(None));
        }
        if !json {
            return Err(ApiError::UnsupportedMediaType);
        }
        let value = if bytes.len() > BLOCKING_PARSE_BYTES {
            tokio::task::spawn_blocking(move || parse(&bytes))
                .await
                .map_err(|e| internal("parsing a request body", e))??
        } else {
            parse(&bytes)?
        };
        Ok(Self(Some(value)))
    }
}

pub(crate) fn is_json(headers: &axum::http::HeaderMap) -> bool {
    let Some(value) = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let essence = value
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// The configured body limit, put in the request extensions by the app so that a 413 can
/// say what it is.
#[derive(Debug, Clone, Copy)]
pub struct BodyLimit(pub usize);

/// The configured body read timeout, put in the request extensions by the app so that a
/// 408 can say what it is.
#[derive(Debug, Clone, Copy)]
pub struct BodyReadTimeout(pub Duration);

impl BodyReadTimeout {
    pub fn of(request: &Request) -> Duration {
        request
            .extensions()
            .get::<BodyReadTimeout>()
            .map_or(Duration::ZERO, |timeout| timeout.0)
    }
}

/// Whether reading a body failed because its deadline passed (the router's
/// `RequestBodyDeadlineLayer`): the timeout is somewhere in the error's source chain.
pub fn is_body_timeout(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut cause = Some(error);
    while let Some(error) = cause {
        if error.is::<tower_http::timeout::TimeoutError>() {
            return true;
        }
        cause = error.source();
    }
    false
}

/// The whole body (decompressed), or the problem of its limit, deadline or coding.
pub(crate) async fn read_body<S: Send + Sync>(
    request: Request,
    state: &S,
) -> Result<Bytes, ApiError> {
    let limit = request
        .extensions()
        .get::<BodyLimit>()
        .map_or(0, |limit| limit.0);
    let timeout = BodyReadTimeout::of(&request);
    let coding = request.extensions().get::<RequestCoding>().copied();
    Bytes::from_request(request, state)
        .await
        .map_err(|rejection| body_rejection(rejection, limit, timeout, coding))
}

fn body_rejection(
    rejection: BytesRejection,
    limit: usize,
    timeout: Duration,
    coding: Option<RequestCoding>,
) -> ApiError {
    if rejection.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge { limit }
    } else if is_body_timeout(&rejection) {
        ApiError::RequestTimeout {
            seconds: timeout.as_secs_f64(),
        }
    } else if let Some(RequestCoding(coding)) = coding {
        ApiError::InvalidContentEncoding {
            coding,
            cause: std::error::Error::source(&rejection)
                .map_or_else(|| rejection.body_text(), |cause| cause.to_string()),
        }
    } else {
        ApiError::MalformedJson(rejection.body_text())
    }
}

/// Parses `bytes` as `T`: syntax errors are 400, data errors 422 with the field's pointer.
///
/// Valid bodies take the plain parser; only a failing one is parsed again with path
/// tracking, which would otherwise copy every map key of the body.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    serde_json::from_slice(bytes).or_else(|_| parse_tracked(bytes))
}

/// [`parse`] with the path of a data error tracked, for its pointer.
fn parse_tracked<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut deserializer = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
        let pointer = pointer(error.path());
        let inner = error.into_inner();
        match inner.classify() {
            serde_json::error::Category::Data => {
                ApiError::invalid(InvalidKind::Schema, pointer, strip_position(&inner))
            }
            _ => ApiError::MalformedJson(inner.to_string()),
        }
    })?;
    deserializer
        .end()
        .map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    Ok(value)
}

/// serde_json appends " at line 1 column 42" to data errors; the pointer says more.
fn strip_position(error: &serde_json::Error) -> String {
    let text = error.to_string();
    match text.rfind(" at line ") {
        Some(at) => text[..at].to_owned(),
        None => text,
    }
}

/// RFC 6901 pointer of a serde path (`~` and `/` escaped).
pub fn pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                out.push('/');
                out.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}

/// A query string of type `T`; a rejection is a 400 naming the parameter.
#[derive(Debug, Clone)]
pub struct ApiQuery<T>(pub T);

impl<S, T> axum::extract::FromRequestParts<S> for ApiQuery<T>
where
    S: Send + Sync,
    T: DeserializeOwned + Send,
{
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        _state: &S,
    ) -> Result<Self, Self::Rejection> {
        let query = parts.uri.query().unwrap_or("");
        serde_urlencoded::from_str(query)
            .map(ApiQuery)
            .map_err(|e| ApiError::InvalidQuery(e.to_string()))
    }
}

/// The `{id}` of a job path; anything that is not a UUID names no job (404).
#[derive(Debug, Clone, Copy)]
pub struct JobId(pub uuid::Uuid);

impl<S: Send + Sync> axum::extract::FromRequestParts<S> for JobId {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        state: &S,
    ) -> Result<Self, Self::Rejection> {
        let params = axum::extract::RawPathParams::from_request_parts(parts, state)
            .await
            .map_err(|_| ApiError::NotFound("no such job".to_owned()))?;
        let raw = params
            .iter()
            .find(|(name, _)| *name == "id")
            .map(|(_, value)| value.to_owned())
            .unwrap_or_default();
        raw.parse()
            .map(JobId)
            .map_err(|_| ApiError::NotFound(format!("no job with id '{raw}'")))
    }
}

/// A JSON response body (`application/json`).
#[derive(Debug, Clone)]
pub struct ApiJsonResponse<T>(pub T);

impl<T: serde::Serialize> axum::response::IntoResponse for ApiJsonResponse<T> {
    fn into_response(self) -> axum::response::Response {
        match serde_json::to_vec(&self.0) {
            Ok(bytes) => json_bytes(axum::http::StatusCode::OK, bytes),
            Err(error) => internal("serialising a response", error).into_response(),
        }
    }
}

/// A response with an already serialised JSON body.
pub fn json_bytes(status: axum::http::StatusCode, bytes: Vec<u8>) -> axum::response::Response {
    use axum::response::IntoResponse;
    (status, [(header::CONTENT_TYPE, "application/json")], bytes).into_response()
}

/// A download: `export`'s bytes with its content type and
/// `Content-Disposition: attachment; filename="..."`.
pub fn download(export: crate::api::usecase::export::Export) -> axum::response::Response {
    use axum::response::IntoResponse;
    let name: String = export
        .filename
        .chars()
        .map(|c| {
            if c.is_ascii_graphic() && c != '"' && c != '\\' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let disposition = format!("attachment; filename=\"{name}\"");
    (
        axum::http::StatusCode::OK,
        [
            (header::CONTENT_TYPE, export.content_type.to_owned()),
            (header::CONTENT_DISPOSITION, disposition),
        ],
        export.bytes,
    )
        .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Body {
        cameras: Vec<Cam>,
    }

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Cam {
        rotation: [[f64; 3]; 3],
    }

    #[test]
    fn data_errors_point_at_the_field() {
        let error = parse::<Body>(
            br#"{"cameras": [{"rotation": [[1,0,0],[0,1,0],[0,0,1]]}, {"rotation": "x"}]}"#,
        )
        .unwrap_err();
        match error {
            ApiError::Invalid {
                pointer, reason, ..
            } => {
                assert_eq!(pointer, "/cameras/1/rotation");
                assert!(reason.starts_with("invalid type: string"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn syntax_errors_are_malformed_json() {
        assert!(matches!(
            parse::<Body>(b"{\"cameras\": ["),
            Err(ApiError::MalformedJson(_))
        ));
        assert!(matches!(
            parse::<Body>(b"{\"cameras\": []} trailing"),
            Err(ApiError::MalformedJson(_))
        ));
    }
}
