//! Every response the committed spec declares is one the server gives: for each operation,
//! status and media type, the request of `openapi_provoke` makes a spawned server answer
//! it, and the answer matches the declaration. A problem has the example's `type`, `title`
//! and `status`; a JSON success validates against the response schema (and so does the
//! example); an event stream's events validate against the event schema; any other body
//! has the declared media type and begins as the example does. The responses no request
//! can cause are listed in [`UNPROVOKED`], each with the reason.
//!
//! The result of each job kind matches exactly one of the result schemas, its own.

use std::collections::BTreeSet;

use serde_json::{Value, json};

use crate::common::app::{Store, TestApp};
use crate::openapi_provoke::{Answer, Servers, reconstruction_request};

crate::on_each_store!(
    every_declared_response_is_the_servers,
    each_job_kinds_result_matches_its_own_result_schema_only,
);

const COMMITTED: &str = include_str!("../../openapi/openapi.json");

/// `(status, operation or "*" for every one, why no request causes it)`.
const UNPROVOKED: &[(u16, &str, &str)] = &[
    (500, "*", "a bug or an I/O failure, which no request causes"),
    (
        507,
        "*",
        "a full disk or quota: tests/disk_full.rs fills a small filesystem",
    ),
    (409, "post /v1/triangulations", KEY_RACE),
    (409, "post /v1/reconstructions", KEY_RACE),
    (409, "post /v1/experiments", KEY_RACE),
    (409, "post /v1/jobs/{id}/rerun", KEY_RACE),
    (503, "get /v1/datasets", STORE_DOWN),
    (503, "post /v1/datasets", STORE_DOWN),
    (503, "post /v1/triangulations", STORE_DOWN),
    (503, "post /v1/reconstructions", STORE_DOWN),
    (503, "post /v1/experiments", STORE_DOWN),
    (503, "get /v1/datasets/{id}", STORE_DOWN),
    (503, "delete /v1/datasets/{id}", STORE_DOWN),
    (503, "get /v1/jobs", STORE_DOWN),
    (503, "get /v1/jobs/{id}", STORE_DOWN),
    (503, "delete /v1/jobs/{id}", STORE_DOWN),
    (503, "post /v1/jobs/{id}/cancel", STORE_DOWN),
    (503, "get /v1/jobs/{id}/events", STORE_DOWN),
    (503, "get /v1/jobs/{id}/figures", STORE_DOWN),
    (503, "get /v1/jobs/{id}/figures/{file}", STORE_DOWN),
    (503, "get /v1/jobs/{id}/report", STORE_DOWN),
    (503, "get /v1/jobs/{id}/result", STORE_DOWN),
    (503, "get /v1/jobs/{id}/input", STORE_DOWN),
    (503, "post /v1/jobs/{id}/rerun", STORE_DOWN),
];

/// A second submission with a key while the first is still being stored: a race, which
/// tests/api/idempotency.rs provokes with concurrent duplicates.
const KEY_RACE: &str = "a duplicate key while the first submission is being stored";

/// A file store that cannot be written makes a submission a 500 (an I/O failure) and
/// `/ready` a 503; only an unreachable database makes the other operations a 503.
const STORE_DOWN: &str = "the database unreachable, which a running test server's store is not";

/// One declared response: an operation, a status and a media type.
struct Declared {
    method: String,
    path: String,
    status: u16,
    media: String,
    /// The media type's example, else its schema's component example.
    example: Option<Value>,
    schema: Value,
}

fn declared(spec: &Value) -> Vec<Declared> {
    let mut all = Vec::new();
    for (path, item) in spec["paths"].as_object().unwrap() {
        for (method, operation) in item.as_object().unwrap() {
            for (status, response) in operation["responses"].as_object().unwrap() {
                let Some(content) = response.get("content").and_then(Value::as_object) else {
                    continue;
                };
                for (media, body) in content {
                    let schema = body["schema"].clone();
                    let example = body.get("example").cloned().or_else(|| {
                        let name = schema["$ref"].as_str()?.rsplit('/').next()?;
                        spec["components"]["schemas"][name].get("example").cloned()
                    });
                    all.push(Declared {
                        method: method.clone(),
                        path: path.clone(),
                        status: status.parse().unwrap(),
                        media: media.clone(),
                        example,
                        schema,
                    });
                }
            }
        }
    }
    all
}

/// A validator of `schema`, its references resolved in the spec's components.
fn validator_of(spec: &Value, schema: &Value) -> jsonschema::Validator {
    let mut root = schema.clone();
    if let Some(object) = root.as_object_mut() {
        object.insert("components".to_owned(), spec["components"].clone());
    }
    jsonschema::validator_for(&root).expect("the schema compiles")
}

fn errors(validator: &jsonschema::Validator, value: &Value) -> Vec<String> {
    validator
        .iter_errors(value)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect()
}

/// The events of a `text/event-stream` body as `{"event": name, "data": text}`.
fn server_sent_events(text: &str) -> Vec<Value> {
    text.split("\n\n")
        .filter(|block| !block.trim().is_empty())
        .map(|block| {
            let field = |name: &str| {
                block
                    .lines()
                    .find_map(|line| line.strip_prefix(name))
                    .map(str::trim)
            };
            json!({"event": field("event:"), "data": field("data:")})
        })
        .collect()
}

/// The media type without its parameters, lowercase.
fn essence(media: &str) -> String {
    media.split(';').next().unwrap().trim().to_ascii_lowercase()
}

/// What is wrong with `answer` as the response `declared`, if anything.
fn mismatch(spec: &Value, declared: &Declared, answer: &Answer) -> Option<String> {
    if answer.status != declared.status {
        let body = String::from_utf8_lossy(&answer.body);
        return Some(format!(
            "status {}: {}",
            answer.status,
            &body[..body.len().min(300)]
        ));
    }
    if essence(&answer.content_type) != essence(&declared.media) {
        return Some(format!("content type {}", answer.content_type));
    }
    let validator = validator_of(spec, &declared.schema);
    let example = declared.example.as_ref();
    match essence(&declared.media).as_str() {
        "application/problem+json" => {
            let Ok(body) = serde_json::from_slice::<Value>(&answer.body) else {
                return Some("the body is not JSON".to_owned());
            };
            let Some(example) = example else {
                return Some("no example".to_owned());
            };
            let same = ["type", "title", "status"]
                .iter()
                .all(|k| body[k] == example[k]);
            let invalid = errors(&validator, &body);
            (!same || !invalid.is_empty())
                .then(|| format!("sent {body}, declared {example} {invalid:?}"))
        }
        "application/json" => {
            let Ok(body) = serde_json::from_slice::<Value>(&answer.body) else {
                return Some("the body is not JSON".to_owned());
            };
            let mut invalid = errors(&validator, &body);
            if let Some(example) = example {
                invalid.extend(
                    errors(&validator, example)
                        .into_iter()
                        .map(|e| format!("the example: {e}")),
                );
            }
            (!invalid.is_empty()).then(|| format!("{invalid:?}"))
        }
        "text/event-stream" => {
            let mut events = server_sent_events(&String::from_utf8_lossy(&answer.body));
            if events.is_empty() {
                return Some("no event".to_owned());
            }
            events.extend(example.cloned());
            let name = declared.schema["$ref"]
                .as_str()
                .unwrap()
                .rsplit('/')
                .next()
                .unwrap();
            let data_schema =
                &spec["components"]["schemas"][name]["properties"]["data"]["contentSchema"];
            let data = validator_of(spec, data_schema);
            let invalid: Vec<String> = events
                .iter()
                .flat_map(|event| {
                    let json: Value =
                        serde_json::from_str(event["data"].as_str().unwrap_or_default())
                            .unwrap_or(Value::Null);
                    errors(&validator, event)
                        .into_iter()
                        .chain(errors(&data, &json))
                })
                .collect();
            (!invalid.is_empty()).then(|| format!("{invalid:?}"))
        }
        "image/png" => (!answer.body.starts_with(b"\x89PNG")).then(|| "not a PNG".to_owned()),
        "application/zip" => (!answer.body.starts_with(b"PK")).then(|| "not a zip".to_owned()),
        "application/vnd.apache.arrow.stream" => {
            (!answer.body.starts_with(&[0xff; 4])).then(|| "not an arrow ipc stream".to_owned())
        }
        _ => {
            let example = example.and_then(Value::as_str).unwrap_or_default();
            let start = example.lines().next().unwrap_or_default();
            let start = start.split("...").next().unwrap_or_default();
            let body = String::from_utf8_lossy(&answer.body);
            (start.is_empty() || !body.starts_with(start)).then(|| {
                format!(
                    "begins {:?}, the example {start:?}",
                    &body[..body.len().min(80)]
                )
            })
        }
    }
}

async fn every_declared_response_is_the_servers(store: Store) {
    let spec: Value = serde_json::from_str(COMMITTED).unwrap();
    let servers = Servers::start(store, spec.clone()).await;
    let mut failures = Vec::new();
    let mut checked = BTreeSet::new();
    for declared in declared(&spec) {
        let at = format!(
            "{} {} {} {}",
            declared.method, declared.path, declared.status, declared.media
        );
        let operation = format!("{} {}", declared.method, declared.path);
        let unprovoked = UNPROVOKED
            .iter()
            .any(|(status, op, _)| *status == declared.status && (*op == "*" || *op == operation));
        let answer = servers
            .provoke(
                &declared.method,
                &declared.path,
                declared.status,
                &declared.media,
            )
            .await;
        match (answer, unprovoked) {
            (None, true) => {}
            (None, false) => failures.push(format!("{at}: no request provokes it")),
            (Some(_), true) => failures.push(format!("{at}: provoked, yet listed as unprovoked")),
            (Some(answer), false) => {
                checked.insert(operation.clone());
                if let Some(why) = mismatch(&spec, &declared, &answer) {
                    failures.push(format!("{at}: {why}"));
                }
            }
        }
    }
    for (status, operation, _) in UNPROVOKED {
        let listed = declared(&spec).iter().any(|d| {
            d.status == *status
                && (*operation == "*" || format!("{} {}", d.method, d.path) == *operation)
        });
        assert!(
            listed,
            "{status} {operation} is listed as unprovoked but not declared"
        );
    }
    assert!(
        failures.is_empty(),
        "{} of the responses differ from the spec:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let operations: BTreeSet<String> = declared(&spec)
        .iter()
        .map(|d| format!("{} {}", d.method, d.path))
        .collect();
    assert_eq!(
        checked, operations,
        "every operation has a response checked"
    );
}

async fn each_job_kinds_result_matches_its_own_result_schema_only(store: Store) {
    let spec: Value = serde_json::from_str(COMMITTED).unwrap();
    let app = TestApp::spawn(store).await;
    let bodies = [
        (
            "/v1/triangulations",
            crate::common::bodies::two_view_request(2),
            "TriangulateResponse",
        ),
        (
            "/v1/reconstructions",
            reconstruction_request(),
            "ReconstructionResultDto",
        ),
        (
            "/v1/experiments",
            json!({"preset": "fig3-position", "trials": 3, "seed": 1}),
            "ExperimentResult",
        ),
    ];
    let result_schema = &spec["paths"]["/v1/jobs/{id}/result"]["get"]["responses"]["200"]["content"]
        ["application/json"]["schema"];
    let one_of = &spec["components"]["schemas"]["JobResultDto"]["oneOf"];
    assert_eq!(one_of.as_array().map(Vec::len), Some(3), "{one_of}");
    for (path, body, own) in bodies {
        let response = app.request(reqwest::Method::POST, path, Some(&body)).await;
        assert_eq!(response.status(), 202, "{path}");
        let job: Value = response.json().await.unwrap();
        let id = job["id"].as_str().unwrap();
        let finished = app.wait_until_finished(id).await;
        assert_eq!(finished["status"], "succeeded", "{finished}");
        let result: Value = app.get_job_result(id).await.json().await.unwrap();
        let invalid = errors(&validator_of(&spec, result_schema), &result);
        assert!(invalid.is_empty(), "{path}: {invalid:?}");
        let matching: Vec<&str> = one_of
            .as_array()
            .unwrap()
            .iter()
            .map(|variant| {
                variant["$ref"]
                    .as_str()
                    .unwrap()
                    .rsplit('/')
                    .next()
                    .unwrap()
            })
            .filter(|name| {
                validator_of(
                    &spec,
                    &json!({"$ref": format!("#/components/schemas/{name}")}),
                )
                .is_valid(&result)
            })
            .collect();
        assert_eq!(matching, [own], "{path}");
    }
}
