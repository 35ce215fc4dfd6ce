//! The problem responses of the operations, for the `responses(...)` of each
//! `#[utoipa::path]`: one type per way to fail, its example the problem document the server
//! sends (rendered by [`ApiError::problem`]).

use std::collections::BTreeMap;

use serde_json::json;
use utoipa::IntoResponses;
use utoipa::openapi::content::ContentBuilder;
use utoipa::openapi::header::{Header, HeaderBuilder};
use utoipa::openapi::response::{Response, ResponseBuilder};
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::openapi::{Ref, RefOr};

use super::budget::OVERLOADED_RETRY_AFTER_S;
use super::config::{ConnectionLimits, DEFAULT_IDEMPOTENCY_RETENTION, Limits};
use super::dto::job::MAX_PAGE;
use super::error::{ApiError, InvalidKind, PROBLEM_JSON};
use super::idempotency_key::{IDEMPOTENCY_KEY, MAX_IDEMPOTENCY_KEY_LEN};
use super::usecase::submit::KEY_IN_FLIGHT_RETRY_S;
use crate::jobs::{RETRY_AFTER_S, STORAGE_RETRY_S};

/// The job id of the examples.
const JOB: &str = "3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11";

type Responses = BTreeMap<String, RefOr<Response>>;

/// The response with `error`'s status: `description`, `error`'s document as the example and
/// `headers`.
fn problem(description: &str, error: &ApiError, headers: Vec<(&str, Header)>) -> Responses {
    let example = serde_json::to_value(error.problem()).unwrap_or_default();
    let content = ContentBuilder::new()
        .schema(Some(Ref::from_schema_name("Problem")))
        .example(Some(example))
        .build();
    let mut response = ResponseBuilder::new()
        .description(description)
        .content(PROBLEM_JSON, content);
    for (name, header) in headers {
        response = response.header(name, header);
    }
    let status = error.status().as_u16().to_string();
    BTreeMap::from([(status, RefOr::T(response.build()))])
}

/// The `Retry-After` header of a response, with `seconds` as its example.
fn retry_after_header(seconds: u64) -> Header {
    HeaderBuilder::new()
        .schema(Some(ObjectBuilder::new().schema_type(Type::Integer)))
        .description(Some("seconds to wait before retrying"))
        .example(Some(json!(seconds)))
        .build()
}

/// 500, which any operation can give.
#[derive(Debug)]
pub struct Internal;

impl IntoResponses for Internal {
    fn responses() -> Responses {
        problem(
            "internal error (details are logged, not shown)",
            &ApiError::Internal,
            Vec::new(),
        )
    }
}

/// 401 with `WWW-Authenticate`: every request but health, readiness and the API's
/// description when a bearer token is configured.
#[derive(Debug)]
pub struct Unauthorized;

impl IntoResponses for Unauthorized {
    fn responses() -> Responses {
        let challenge = HeaderBuilder::new()
            .schema(Some(ObjectBuilder::new().schema_type(Type::String)))
            .example(Some(json!("Bearer")))
            .build();
        problem(
            "a bearer token is configured and this request lacks a valid one",
            &ApiError::Unauthorized,
            vec![("WWW-Authenticate", challenge)],
        )
    }
}

/// 403: a token was given that lacks the scope the request needs.
#[derive(Debug)]
pub struct Forbidden;

impl IntoResponses for Forbidden {
    fn responses() -> Responses {
        problem(
            "the token lacks the scope this request needs (`read` for GET, `write` otherwise)",
            &ApiError::Forbidden("write"),
            Vec::new(),
        )
    }
}

/// 408 with `Connection: close`: the body did not arrive within `--body-read-timeout`.
fn body_timeout() -> Responses {
    let error = ApiError::RequestTimeout {
        seconds: ConnectionLimits::default().body_read_timeout.as_secs_f64(),
    };
    problem(
        "the body did not arrive in time; the connection is closed",
        &error,
        Vec::new(),
    )
}

/// 400, 408, 413 and 415: a JSON body rejected before its fields are read.
#[derive(Debug)]
pub struct RejectedBody;

impl IntoResponses for RejectedBody {
    fn responses() -> Responses {
        let malformed =
            ApiError::MalformedJson("EOF while parsing an object at line 1 column 12".to_owned());
        let too_large = ApiError::PayloadTooLarge {
            limit: Limits::default().max_body_bytes,
        };
        let mut responses = problem("the body is not JSON", &malformed, Vec::new());
        responses.extend(problem(
            "the body exceeds the size limit",
            &too_large,
            Vec::new(),
        ));
        responses.extend(problem(
            "the content type is not application/json",
            &ApiError::UnsupportedMediaType,
            Vec::new(),
        ));
        responses.extend(body_timeout());
        responses
    }
}

/// 400, 408, 413 and 415: a `multipart/form-data` body rejected before its parts are read.
#[derive(Debug)]
pub struct RejectedMultipart;

impl IntoResponses for RejectedMultipart {
    fn responses() -> Responses {
        let malformed =
            ApiError::MalformedMultipart("error parsing `multipart/form-data` request".to_owned());
        let too_large = ApiError::PayloadTooLarge {
            limit: Limits::default().max_body_bytes,
        };
        let mut responses = problem("the body is not multipart", &malformed, Vec::new());
        responses.extend(problem(
            "the body exceeds the size limit",
            &too_large,
            Vec::new(),
        ));
        responses.extend(problem(
            "the content type is not multipart/form-data",
            &ApiError::NotMultipart,
            Vec::new(),
        ));
        responses.extend(body_timeout());
        responses
    }
}

/// 422 of a COLMAP upload: a part missing or unknown (`/problems/invalid-body`, `pointer`
/// names the part) or a file that cannot be read (`/problems/invalid-colmap-model`).
#[derive(Debug)]
pub struct InvalidColmapUpload;

impl IntoResponses for InvalidColmapUpload {
    fn responses() -> Responses {
        problem(
            "a part is missing or unknown, or a file cannot be read (the detail names it and \
             the byte offset or line)",
            &ApiError::InvalidColmapModel(
                "images.bin: truncated at byte 1032: expected 8 bytes of image 3 tx".to_owned(),
            ),
            Vec::new(),
        )
    }
}

/// The 422 of a body whose field is invalid, with `error` as the example.
fn invalid(error: &ApiError) -> Responses {
    problem("a field is invalid; `pointer` names it", error, Vec::new())
}

/// 422 of a triangulation request.
#[derive(Debug)]
pub struct InvalidTriangulation;

impl IntoResponses for InvalidTriangulation {
    fn responses() -> Responses {
        invalid(&ApiError::invalid(
            InvalidKind::Camera,
            "/cameras/1/rotation",
            "not a rotation: det = -1.000",
        ))
    }
}

/// 422 of a reconstruction request.
#[derive(Debug)]
pub struct InvalidReconstruction;

impl IntoResponses for InvalidReconstruction {
    fn responses() -> Responses {
        invalid(&ApiError::invalid(
            InvalidKind::Camera,
            "/cameras",
            "a reconstruction needs at least 2 cameras, got 1",
        ))
    }
}

/// 422 of an experiment request.
#[derive(Debug)]
pub struct InvalidExperiment;

impl IntoResponses for InvalidExperiment {
    fn responses() -> Responses {
        invalid(&ApiError::invalid(
            InvalidKind::Spec,
            "/preset",
            "unknown preset 'fig99' (see GET /v1/experiments/presets)",
        ))
    }
}

/// 429 with `Retry-After`: a job submitted to a full queue.
#[derive(Debug)]
pub struct QueueFull;

impl IntoResponses for QueueFull {
    fn responses() -> Responses {
        let retry_after = retry_after_header(RETRY_AFTER_S);
        let error = ApiError::QueueFull {
            queued: Limits::default().max_queued_jobs,
            retry_after_s: RETRY_AFTER_S,
        };
        problem(
            "the job queue is full; retry after `Retry-After` seconds",
            &error,
            vec![("Retry-After", retry_after)],
        )
    }
}

/// 503 with `Retry-After`: `POST /v1/triangulate` while concurrent requests hold the budget
/// of points in flight.
#[derive(Debug)]
pub struct Overloaded;

impl IntoResponses for Overloaded {
    fn responses() -> Responses {
        let retry_after = retry_after_header(OVERLOADED_RETRY_AFTER_S);
        let budget = Limits::default().max_points_in_flight;
        let error = ApiError::Overloaded {
            points: 100_000,
            budget,
            retry_after_s: OVERLOADED_RETRY_AFTER_S,
        };
        problem(
            "the requests in flight hold the budget of points (`--max-points-in-flight`), or \
             the request was still computing at the end of its time budget \
             (`--triangulate-time-budget`, `/problems/time-budget-exceeded`); retry after \
             `Retry-After` seconds, or submit a job",
            &error,
            vec![("Retry-After", retry_after)],
        )
    }
}

/// 400: a query parameter of the job list.
#[derive(Debug)]
pub struct InvalidQuery;

impl IntoResponses for InvalidQuery {
    fn responses() -> Responses {
        let error =
            ApiError::InvalidQuery(format!("limit must be between 1 and {MAX_PAGE}, got 0"));
        problem("a query parameter is invalid", &error, Vec::new())
    }
}

/// 404: no job with the path's id.
#[derive(Debug)]
pub struct JobNotFound;

impl IntoResponses for JobNotFound {
    fn responses() -> Responses {
        let error = ApiError::NotFound(format!("no job with id {JOB}"));
        problem("no such job", &error, Vec::new())
    }
}

/// 404: no job with the path's id, or no figure of that name.
#[derive(Debug)]
pub struct FigureNotFound;

impl IntoResponses for FigureNotFound {
    fn responses() -> Responses {
        let error = ApiError::NotFound(format!("job {JOB} has no figure 'errors.svg'"));
        problem("no such job, or it has no such figure", &error, Vec::new())
    }
}

/// 409: the job's status does not allow the request (a result of an unfinished job,
/// cancelling a finished one, deleting an unfinished one).
#[derive(Debug)]
pub struct JobConflict;

impl IntoResponses for JobConflict {
    fn responses() -> Responses {
        let error = ApiError::Conflict(format!("job {JOB} is running, it has no result"));
        problem(
            "the job is not in a state that allows this",
            &error,
            Vec::new(),
        )
    }
}

/// 404: no dataset with the path's id.
#[derive(Debug)]
pub struct DatasetNotFound;

impl IntoResponses for DatasetNotFound {
    fn responses() -> Responses {
        let error =
            ApiError::NotFound("no dataset with id 'fountain-p12' (see GET /v1/datasets)".into());
        problem("no such dataset", &error, Vec::new())
    }
}

/// 422 of a dataset upload: a field of `dataset.json` or `tracks.json` is invalid, or the
/// dataset exceeds an upload limit.
#[derive(Debug)]
pub struct InvalidDataset;

impl IntoResponses for InvalidDataset {
    fn responses() -> Responses {
        invalid(&ApiError::invalid(
            InvalidKind::Dataset,
            "/tracks/tracks/12/observations/1",
            "view 9 out of range",
        ))
    }
}

/// 409: an upload whose id is that of a bundled or an uploaded dataset.
#[derive(Debug)]
pub struct DatasetExists;

impl IntoResponses for DatasetExists {
    fn responses() -> Responses {
        let error =
            ApiError::Conflict("dataset my-scene exists (uploaded): delete it first".into());
        problem(
            "a dataset with this id exists (bundled or uploaded)",
            &error,
            Vec::new(),
        )
    }
}

/// 409: deleting a bundled dataset.
#[derive(Debug)]
pub struct BundledDataset;

impl IntoResponses for BundledDataset {
    fn responses() -> Responses {
        let error = ApiError::Conflict(
            "dataset fountain-p11 is bundled with trilab and cannot be deleted".into(),
        );
        problem(
            "the dataset is bundled with trilab (only uploaded ones can be deleted)",
            &error,
            Vec::new(),
        )
    }
}

/// 503: the job store cannot be written.
#[derive(Debug)]
pub struct Unavailable;

impl IntoResponses for Unavailable {
    fn responses() -> Responses {
        let error = ApiError::Unavailable("job store is not writable".to_owned());
        problem("the store cannot be written", &error, Vec::new())
    }
}

/// 503 with `Retry-After`: the store (the database) cannot be reached; nothing was done.
#[derive(Debug)]
pub struct StoreUnavailable;

impl IntoResponses for StoreUnavailable {
    fn responses() -> Responses {
        let retry_after = retry_after_header(RETRY_AFTER_S);
        let error = ApiError::StoreUnavailable {
            retry_after_s: RETRY_AFTER_S,
        };
        problem(
            "the store cannot be reached (the database is down); answered within the \
             connection timeout, retry after `Retry-After` seconds",
            &error,
            vec![("Retry-After", retry_after)],
        )
    }
}

/// 507 with `Retry-After`: the store has no space left for the job or dataset; nothing was
/// stored.
#[derive(Debug)]
pub struct InsufficientStorage;

impl IntoResponses for InsufficientStorage {
    fn responses() -> Responses {
        let retry_after = retry_after_header(STORAGE_RETRY_S);
        let error = ApiError::InsufficientStorage {
            what: "the job",
            retry_after_s: STORAGE_RETRY_S,
        };
        problem(
            "the store has no space left (device or quota full); nothing was stored, retry \
             after `Retry-After` seconds",
            &error,
            vec![("Retry-After", retry_after)],
        )
    }
}

/// `responses` with those of `more`; where both have a status, the first example stays and
/// the descriptions are joined.
fn merged(mut responses: Responses, more: Responses) -> Responses {
    for (status, response) in more {
        match (responses.get_mut(&status), response) {
            (Some(RefOr::T(existing)), RefOr::T(response)) => {
                existing.description =
                    format!("{}; or {}", existing.description, response.description);
            }
            (_, response) => {
                responses.insert(status, response);
            }
        }
    }
    responses
}

/// 400 and 422 of a download query: an unknown `format`, a missing or unknown `method`.
#[derive(Debug)]
pub struct InvalidDownload;

impl IntoResponses for InvalidDownload {
    fn responses() -> Responses {
        let format = ApiError::InvalidQuery(
            "format: unknown format 'xyz': give one of json, csv, ply, ply-ascii, colmap, arrow"
                .into(),
        );
        let method = ApiError::invalid(
            InvalidKind::Method,
            "/methods",
            "give method=ID for format csv: one of midpoint, l2",
        );
        let mut responses = problem("`format` is not a format", &format, Vec::new());
        responses.extend(problem(
            "the format needs one method and `method` names none of the result's, or the \
             cameras cannot be written in it",
            &method,
            Vec::new(),
        ));
        responses
    }
}

/// 400, 413, 415 and 422 of `POST /v1/triangulate` with its download query.
#[derive(Debug)]
pub struct RejectedTriangulation;

impl IntoResponses for RejectedTriangulation {
    fn responses() -> Responses {
        let body = merged(RejectedBody::responses(), InvalidTriangulation::responses());
        with_triangulation_body(merged(body, InvalidDownload::responses()))
    }
}

/// `responses` with the 415 of a triangulation body (JSON or Arrow).
fn with_triangulation_body(mut responses: Responses) -> Responses {
    responses.extend(problem(
        "the content type is neither application/json nor application/vnd.apache.arrow.stream",
        &ApiError::UnsupportedBodyType("application/json or application/vnd.apache.arrow.stream"),
        Vec::new(),
    ));
    responses
}

/// 406: an `Accept` that takes neither JSON nor an Arrow IPC stream.
#[derive(Debug)]
pub struct NotAcceptableResult;

impl IntoResponses for NotAcceptableResult {
    fn responses() -> Responses {
        problem(
            "`Accept` takes none of the media types of the result (without `format`)",
            &ApiError::NotAcceptable(
                "application/json, application/vnd.apache.arrow.stream".to_owned(),
            ),
            Vec::new(),
        )
    }
}

/// 400, 409 and 422 of the `Idempotency-Key` header of a submission.
fn idempotency() -> Responses {
    let invalid = ApiError::InvalidHeader {
        header: IDEMPOTENCY_KEY,
        reason: format!("is 300 characters long, the limit is {MAX_IDEMPOTENCY_KEY_LEN}"),
    };
    let reused = ApiError::IdempotencyKeyReused {
        header: IDEMPOTENCY_KEY,
        retention_s: DEFAULT_IDEMPOTENCY_RETENTION.as_secs(),
    };
    let in_flight = ApiError::IdempotencyConflict {
        header: IDEMPOTENCY_KEY,
        retry_after_s: KEY_IN_FLIGHT_RETRY_S,
    };
    let mut responses = problem(
        "the `Idempotency-Key` header is empty, too long or not visible ascii (`header` \
         names it)",
        &invalid,
        Vec::new(),
    );
    responses.extend(problem(
        "the `Idempotency-Key` was used within its retention for a request with another \
         body (`/problems/idempotency-key-reused`)",
        &reused,
        Vec::new(),
    ));
    responses.extend(problem(
        "the job of an earlier request with the same `Idempotency-Key` is still being \
         stored (`/problems/idempotency-conflict`); retry after `Retry-After` seconds",
        &in_flight,
        vec![("Retry-After", retry_after_header(KEY_IN_FLIGHT_RETRY_S))],
    ));
    responses
}

/// The body, field and `Idempotency-Key` problems of a job submission whose 422 of an
/// invalid field is `invalid`'s.
fn submission(invalid: Responses) -> Responses {
    merged(merged(RejectedBody::responses(), invalid), idempotency())
}

/// 400, 408, 409, 413, 415 and 422 of `POST /v1/triangulations`.
#[derive(Debug)]
pub struct TriangulationSubmission;

impl IntoResponses for TriangulationSubmission {
    fn responses() -> Responses {
        with_triangulation_body(submission(InvalidTriangulation::responses()))
    }
}

/// 400, 408, 409, 413, 415 and 422 of `POST /v1/reconstructions`.
#[derive(Debug)]
pub struct ReconstructionSubmission;

impl IntoResponses for ReconstructionSubmission {
    fn responses() -> Responses {
        submission(InvalidReconstruction::responses())
    }
}

/// 400, 408, 409, 413, 415 and 422 of `POST /v1/experiments`.
#[derive(Debug)]
pub struct ExperimentSubmission;

impl IntoResponses for ExperimentSubmission {
    fn responses() -> Responses {
        submission(InvalidExperiment::responses())
    }
}

/// 400, 408, 409, 413, 415 and 422 of `POST /v1/jobs/{id}/rerun`: those of the job kind's
/// submission, with pointers into the patched input.
#[derive(Debug)]
pub struct RerunSubmission;

impl IntoResponses for RerunSubmission {
    fn responses() -> Responses {
        let invalid = problem(
            "a field of the patched input is invalid, as a submission of the job's kind \
             checks it; `pointer` names it in the input",
            &ApiError::invalid(
                InvalidKind::Camera,
                "/cameras/1/rotation",
                "not a rotation: det = -1.000",
            ),
            Vec::new(),
        );
        submission(invalid)
    }
}
