//! Submitting a job: the request checked off the async runtime, its input stored and queued,
//! and, with an idempotency key, the job of an earlier identical submission given instead of
//! a new one.
//!
//! Two submissions are the same when their kinds and checked inputs are: the fingerprint
//! kept with the key is the SHA-256 of the kind and a JSON input as canonical JSON (object
//! keys sorted, no whitespace), so the order of a body's fields does not matter; an input
//! of another media type (an Arrow stream) is fingerprinted by that media type and its
//! stored bytes ([`document_fingerprint`]).

use std::sync::Arc;
use std::time::Duration;

use serde_json::Value;
use sha2::{Digest, Sha256};
use time::OffsetDateTime;

use crate::api::dto::job_meta::JobMeta;
use crate::api::error::{ApiError, InvalidKind, internal};
use crate::api::idempotency_key::IDEMPOTENCY_KEY;
use crate::api::retry_hints::retry_when_full;
use crate::api::submission_headers::SubmissionHeaders;
use crate::api::usecase::queue_errors::queue_error;
use crate::jobs::{Document, IdempotencyKey, JobRecord, JobService, QueueError, Submission};

/// `Retry-After` of a submission whose key's job is being stored, seconds.
pub const KEY_IN_FLIGHT_RETRY_S: u64 = 1;

/// A checked input, as the job stores it.
#[derive(Debug, Clone, PartialEq)]
pub enum CheckedInput {
    /// A JSON document: refused when a string holds U+0000, fingerprinted as canonical JSON.
    Json(Value),
    /// A document of another media type, stored and fingerprinted as it is.
    Document(Document),
}

/// Where submissions go and how long their keys last.
#[derive(Debug, Clone)]
pub struct Submitter {
    pub jobs: Arc<dyn JobService>,
    pub retention: Duration,
    /// Jobs this server runs at once, for the `Retry-After` of a full queue.
    pub workers: usize,
}

impl Submitter {
    /// Runs `check` on the blocking pool (checking and serialising a large request takes a
    /// while) and submits what it returns as the JSON input of a `kind` job.
    pub async fn submit_checked<T: serde::Serialize>(
        &self,
        kind: &'static str,
        headers: SubmissionHeaders,
        meta: JobMeta,
        check: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
    ) -> Result<JobRecord, ApiError> {
        self.submit_input(kind, headers, meta, move || {
            let input = check()?;
            serde_json::to_value(&input)
                .map(CheckedInput::Json)
                .map_err(|e| internal("storing a job's input", e))
        })
        .await
    }

    /// Stores and queues a `kind` job with the input `check` gives (run on the blocking
    /// pool, with the input's serialisation and fingerprint) and the job fields `meta`;
    /// with an idempotency key, the job of the earlier submission of the same kind, input
    /// and job fields under that key when there is one.
    ///
    /// A string of a JSON input or of the job fields (name, labels, notification) holding
    /// U+0000 is a 422: PostgreSQL's JSONB cannot store it, and both stores refuse it so
    /// that a job is accepted by one exactly when it is by the other.
    pub async fn submit_input(
        &self,
        kind: &'static str,
        headers: SubmissionHeaders,
        meta: JobMeta,
        check: impl FnOnce() -> Result<CheckedInput, ApiError> + Send + 'static,
    ) -> Result<JobRecord, ApiError> {
        let job = (!meta.is_empty())
            .then(|| serde_json::to_value(&meta))
            .transpose()
            .map_err(|e| internal("storing a job's fields", e))?;
        if let Some(pointer) = job
            .as_ref()
            .and_then(|job| nul_character(job, String::new()))
        {
            return Err(holds_nul(pointer));
        }
        let keyed = headers.key.is_some();
        let (input, fingerprint) = tokio::task::spawn_blocking(move || {
            let (input, fingerprint) = match check()? {
                CheckedInput::Json(value) => {
                    if let Some(pointer) = nul_character(&value, String::new()) {
                        return Err(holds_nul(pointer));
                    }
                    let fingerprint = keyed.then(|| fingerprint(kind, &value, job.as_ref()));
                    (Document::from_json(&value), fingerprint)
                }
                CheckedInput::Document(document) => {
                    let fingerprint =
                        keyed.then(|| document_fingerprint(kind, &document, job.as_ref()));
                    (document, fingerprint)
                }
            };
            Ok((input, fingerprint))
        })
        .await
        .map_err(|e| internal("checking a job's input", e))??;
        let mut submission = Submission::new(kind, input);
        submission.idempotency = match (headers.key, fingerprint) {
            (Some(key), Some(fingerprint)) => Some(IdempotencyKey {
                key,
                fingerprint,
                expires_at: OffsetDateTime::now_utc() + self.retention,
            }),
            _ => None,
        };
        submission.notify = meta.notification();
        submission.name = meta.name;
        submission.labels = meta.labels;
        submission.request_id = headers.request_id;
        self.jobs
            .submit(submission)
            .await
            .map_err(|error| self.submission_error(error))
    }

    fn submission_error(&self, error: QueueError) -> ApiError {
        match error {
            QueueError::KeyReused { .. } => ApiError::IdempotencyKeyReused {
                header: IDEMPOTENCY_KEY,
                retention_s: self.retention.as_secs(),
            },
            QueueError::KeyInFlight { .. } => ApiError::IdempotencyConflict {
                header: IDEMPOTENCY_KEY,
                retry_after_s: KEY_IN_FLIGHT_RETRY_S,
            },
            QueueError::Full { queued } => ApiError::QueueFull {
                queued,
                retry_after_s: retry_when_full(self.jobs.timings(), self.workers),
            },
            other => queue_error(other),
        }
    }
}

/// The fingerprint of a submission: SHA-256 (lowercase hex) of `kind`, a newline and
/// `input` as canonical JSON, and with job fields (name, labels, notification) a newline
/// and those as canonical JSON.
pub fn fingerprint(kind: &str, input: &Value, job: Option<&Value>) -> String {
    let mut hasher = Sha256::new();
    hasher.update(kind.as_bytes());
    hasher.update(b"\n");
    write_canonical(input, &mut hasher);
    if let Some(job) = job {
        hasher.update(b"\n");
        write_canonical(job, &mut hasher);
    }
    format!("{:x}", hasher.finalize())
}

/// The fingerprint of a submission whose input is a document of another media type than
/// JSON: SHA-256 (lowercase hex) of `kind`, a newline, the media type, a newline, the
/// document's length in bytes (decimal), a newline and its bytes, and with job fields a
/// newline and those as canonical JSON. A job's JSON input is an object, its canonical JSON
/// starting with `{` where a media type starts with a letter: no JSON submission has the
/// fingerprint of a document's.
pub fn document_fingerprint(kind: &str, input: &Document, job: Option<&Value>) -> String {
    let mut hasher = Sha256::new();
    hasher.update(kind.as_bytes());
    hasher.update(b"\n");
    hasher.update(input.media_type.as_bytes());
    hasher.update(format!("\n{}\n", input.bytes.len()).as_bytes());
    hasher.update(&input.bytes);
    if let Some(job) = job {
        hasher.update(b"\n");
        write_canonical(job, &mut hasher);
    }
    format!("{:x}", hasher.finalize())
}

/// Feeds `value` as JSON with sorted object keys and no whitespace to `hasher`.
fn write_canonical(value: &Value, hasher: &mut Sha256) {
    match value {
        Value::Array(items) => {
            hasher.update(b"[");
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    hasher.update(b",");
                }
                write_canonical(item, hasher);
            }
            hasher.update(b"]");
        }
        Value::Object(fields) => {
            let mut sorted: Vec<_> = fields.iter().collect();
            sorted.sort_by(|a, b| a.0.cmp(b.0));
            hasher.update(b"{");
            for (i, (key, item)) in sorted.into_iter().enumerate() {
                if i > 0 {
                    hasher.update(b",");
                }
                hasher.update(Value::String(key.clone()).to_string().as_bytes());
                hasher.update(b":");
                write_canonical(item, hasher);
            }
            hasher.update(b"}");
        }
        scalar => hasher.update(scalar.to_string().as_bytes()),
    }
}

/// The 422 of a string holding U+0000 at `pointer`.
fn holds_nul(pointer: String) -> ApiError {
    ApiError::invalid(
        InvalidKind::Schema,
        pointer,
        "holds the character U+0000, which a stored job cannot",
    )
}

/// The JSON pointer of the first string (value or key) holding U+0000.
fn nul_character(value: &Value, at: String) -> Option<String> {
    let escape = |key: &str| key.replace('~', "~0").replace('/', "~1");
    match value {
        Value::String(text) => text.contains('\0').then_some(at),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, item)| nul_character(item, format!("{at}/{i}"))),
        Value::Object(fields) => fields.iter().find_map(|(key, item)| {
            let here = format!("{at}/{}", escape(key));
            if key.contains('\0') {
                Some(here)
            } else {
                nul_character(item, here)
            }
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    #[test]
    fn the_fingerprint_ignores_key_order_and_tells_kinds_and_values_apart() {
        let a = json!({"points": [1, 2.5, {"x": -0.0, "y": "é"}], "methods": ["l2"]});
        let b: Value =
            serde_json::from_str(r#"{"methods":["l2"],"points":[1,2.5,{"y":"é","x":-0.0}]}"#)
                .unwrap();
        assert_eq!(
            fingerprint("triangulation", &a, None),
            fingerprint("triangulation", &b, None)
        );
        assert_eq!(fingerprint("triangulation", &a, None).len(), 64);
        assert_ne!(
            fingerprint("triangulation", &a, None),
            fingerprint("reconstruction", &a, None)
        );
        let c = json!({"points": [1, 2.5, {"x": 0.0, "y": "é"}], "methods": ["l2"]});
        assert_ne!(
            fingerprint("triangulation", &a, None),
            fingerprint("triangulation", &c, None)
        );
        let job = json!({"name": "n"});
        assert_ne!(
            fingerprint("triangulation", &a, Some(&job)),
            fingerprint("triangulation", &a, None)
        );
        // A key and its value do not run together into another document's.
        assert_ne!(
            fingerprint("k", &json!({"a": "b,c"}), None),
            fingerprint("k", &json!({"a": "b", "c": null}), None)
        );
    }

    #[test]
    fn a_document_is_fingerprinted_by_its_media_type_and_bytes() {
        let arrow =
            |bytes: &[u8]| Document::new("application/vnd.apache.arrow.stream", bytes.to_vec());
        let a = document_fingerprint("triangulation", &arrow(b"\xff\xff"), None);
        assert_eq!(
            a,
            document_fingerprint("triangulation", &arrow(b"\xff\xff"), None)
        );
        assert_eq!(a.len(), 64);
        assert_ne!(
            a,
            document_fingerprint("triangulation", &arrow(b"\xff\xfe"), None)
        );
        assert_ne!(
            a,
            document_fingerprint("reconstruction", &arrow(b"\xff\xff"), None)
        );
        let job = json!({"name": "n"});
        assert_ne!(
            a,
            document_fingerprint("triangulation", &arrow(b"\xff\xff"), Some(&job))
        );
        let other = Document::new("application/x-other", b"\xff\xff".to_vec());
        assert_ne!(a, document_fingerprint("triangulation", &other, None));
        // The same bytes as a JSON input's canonical text are another submission.
        let json = Document::json(br#"{"a":1}"#.to_vec());
        assert_ne!(
            document_fingerprint("k", &json, None),
            fingerprint("k", &json!({"a": 1}), None)
        );
    }

    #[test]
    fn a_nul_character_is_found_at_its_pointer() {
        let input = json!({"a": [{"b/c": "x\u{0}"}]});
        assert_eq!(nul_character(&input, String::new()).unwrap(), "/a/0/b~1c");
        assert_eq!(nul_character(&json!({"a": "x"}), String::new()), None);
    }
}
