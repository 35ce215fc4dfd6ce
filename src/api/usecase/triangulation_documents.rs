//! A triangulation job's documents. Its input is the checked request as JSON, or as an
//! Arrow IPC stream when it was submitted as one ([`crate::api::dto::request_to_arrow`]);
//! its result has the input's media type: the JSON document with every point field
//! (served with the input's `fields`), or the Arrow stream with the input's `fields`. Here
//! they are written from the wire types and read back into them, for the job kind, the job
//! routes and the report page.

use serde::Deserialize;
use serde_json::Value;

use crate::api::config::Limits;
use crate::api::dto::arrow_request::request_from_arrow;
use crate::api::dto::arrow_response::write_arrow;
use crate::api::dto::fields::Fields;
use crate::api::dto::point_results::MethodPoints;
use crate::api::dto::request_to_arrow::request_to_arrow;
use crate::api::dto::response_from_arrow::response_from_arrow;
use crate::api::dto::triangulate::{TriangulateRequest, TriangulateResponse};
use crate::api::dto::triangulate_json_sorted::write_sorted_json;
use crate::api::error::{ApiError, internal};
use crate::api::usecase::submit::CheckedInput;
use crate::io::arrow::ARROW_STREAM;
use crate::jobs::{Document, JSON};

/// The input of a checked `request` whose body was an Arrow stream (`arrow`) or JSON: a
/// stream for a stream, unless the request holds what a stream cannot (then JSON).
///
/// # Errors
/// 500: the request does not serialise (it always does).
pub fn input_of(request: TriangulateRequest, arrow: bool) -> Result<CheckedInput, ApiError> {
    if arrow && let Some(bytes) = request_to_arrow(&request)? {
        return Ok(CheckedInput::Document(Document::new(ARROW_STREAM, bytes)));
    }
    serde_json::to_value(&request)
        .map(CheckedInput::Json)
        .map_err(|e| internal("storing a job's input", e))
}

/// The request of a stored input.
///
/// # Errors
/// An input that does not parse, or of a media type a triangulation has not.
pub fn read_request(input: &Document, limits: &Limits) -> Result<TriangulateRequest, String> {
    match input.media_type.as_str() {
        ARROW_STREAM => request_from_arrow(&input.bytes, limits).map_err(|e| e.to_string()),
        JSON => TriangulateRequest::from_json(&input.bytes).map_err(|e| e.to_string()),
        other => Err(format!("a triangulation has no {other} input")),
    }
}

/// The stored input as the JSON document a JSON submission of it stores.
///
/// # Errors
/// As [`read_request`].
pub fn request_json(input: &Document, limits: &Limits) -> Result<Vec<u8>, String> {
    if input.is_json() {
        return Ok(input.bytes.clone());
    }
    Ok(Document::from_json(&request_value(input, limits)?).bytes)
}

/// The stored input as a JSON value (a JSON input of any kind as it is).
///
/// # Errors
/// As [`read_request`].
pub fn request_value(input: &Document, limits: &Limits) -> Result<Value, String> {
    if input.is_json() {
        return input.parse_json();
    }
    serde_json::to_value(read_request(input, limits)?).map_err(|e| e.to_string())
}

/// Whether a JSON input names `options.fields` (read without building the request).
pub fn json_input_has_fields(input: &Document) -> Result<bool, String> {
    #[derive(Deserialize)]
    struct Input {
        #[serde(default)]
        options: Option<Value>,
    }
    input
        .parse_json::<Input>()
        .map(|input| input.options.is_some_and(|o| o.get("fields").is_some()))
}

/// The result document of `methods`, of the input's `media_type` and with its `fields`:
/// an Arrow stream with those fields, or the JSON document with every field.
///
/// # Errors
/// 500: the result does not serialise (it always does).
pub fn result_document(
    methods: &[MethodPoints],
    fields: Option<Fields>,
    media_type: &str,
) -> Result<Document, ApiError> {
    if media_type == ARROW_STREAM {
        let bytes = write_arrow(methods, fields.unwrap_or_default())?;
        return Ok(Document::new(ARROW_STREAM, bytes));
    }
    write_sorted_json(methods)
        .map(Document::json)
        .map_err(|e| internal("serialising a result", e))
}

/// The response of a stored result.
///
/// # Errors
/// A result that does not parse, or of a media type a triangulation has not.
pub fn read_response(result: &Document) -> Result<TriangulateResponse, String> {
    match result.media_type.as_str() {
        ARROW_STREAM => response_from_arrow(&result.bytes),
        JSON => result.parse_json(),
        other => Err(format!("a triangulation has no {other} result")),
    }
}
