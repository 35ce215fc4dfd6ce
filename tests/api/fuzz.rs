//! Fuzzing every request body and query of the service over HTTP: arbitrary bytes,
//! arbitrary JSON built from the API's own field names, and valid bodies with one subtree
//! replaced by an arbitrary value, for every POST body; arbitrary query strings and path
//! ids for the GET routes. On every input: no 5xx, no hang, and every 4xx is a problem
//! document (RFC 9457) whose status field equals the response's.
//!
//! Inputs come from proptest strategies drawn by a seeded runner (`FUZZ_SEED`, a fixed one
//! by default) and sent in order; `FUZZ_CASES` sets the inputs per target and strategy (40
//! by default: a few seconds for all targets in a debug build) and `scripts/fuzz-api.sh`
//! runs many more. The service runs with no workers (submitted jobs are stored, never run)
//! and small limits, so that an accepted input costs nothing.

use std::time::Duration;

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::{Value, json};

use crate::common::app::{Store, TestApp};
use crate::common::bodies::{camera, two_view_request};

const DEFAULT_CASES: usize = 40;
const DEFAULT_SEED: u64 = 0x00f0_22ed_a91b_0d1e;

/// The API's field names and enum values: arbitrary objects use them as keys and strings,
/// so that generated documents reach past the first unknown field.
const WORDS: &[&str] = &[
    "cameras",
    "points",
    "methods",
    "options",
    "observations",
    "camera",
    "pixel",
    "id",
    "intrinsics",
    "fx",
    "fy",
    "cx",
    "cy",
    "rotation",
    "translation",
    "center",
    "projection",
    "distortion",
    "model",
    "params",
    "width",
    "height",
    "uncertainty",
    "covariance",
    "pixel_sigma",
    "tracks",
    "ground_truth",
    "estimation",
    "threshold_px",
    "ransac",
    "seed",
    "preset",
    "trials",
    "spec",
    "kind",
    "sensitivity",
    "levels",
    "noise",
    "dataset",
    "subsets",
    "runs",
    "format",
    "tracks",
    "views",
    "name",
    "midpoint",
    "l2",
    "dlt",
    "json",
    "csv",
    "ply",
    "colmap",
    "fig3-position",
    "real_reconstruction",
    "fountain-p11",
];

fn cases() -> usize {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

fn runner() -> TestRunner {
    let seed = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(DEFAULT_SEED);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

fn draw<T: std::fmt::Debug>(runner: &mut TestRunner, strategy: &impl Strategy<Value = T>) -> T {
    strategy.new_tree(runner).expect("strategy draws").current()
}

fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(WORDS).prop_map(str::to_owned),
        1 => ".{0,12}",
    ]
}

fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<i64>().prop_map(Value::from),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(Value::from),
        (-3i64..1_000_000).prop_map(Value::from),
        (-1e3f64..1e3).prop_map(Value::from),
    ]
}

fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        number(),
        word().prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            proptest::collection::vec((word(), inner), 0..6)
                .prop_map(|entries| Value::Object(entries.into_iter().collect())),
        ]
    })
}

/// Every subtree's JSON pointer, the root included.
fn pointers(value: &Value, at: String, out: &mut Vec<String>) {
    match value {
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                pointers(item, format!("{at}/{i}"), out);
            }
        }
        Value::Object(map) => {
            for (key, item) in map {
                pointers(
                    item,
                    format!("{at}/{}", key.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        _ => {}
    }
    out.push(at);
}

/// `valid` with one subtree (picked by `index`) replaced by `replacement`.
fn mutated(valid: &Value, index: prop::sample::Index, replacement: Value) -> Value {
    let mut all = Vec::new();
    pointers(valid, String::new(), &mut all);
    let pointer = index.get(&all);
    let mut body = valid.clone();
    if pointer.is_empty() {
        return replacement;
    }
    *body.pointer_mut(pointer).expect("a pointer of the body") = replacement;
    body
}

/// A valid body of each POST route that takes JSON.
fn targets() -> Vec<(&'static str, Value)> {
    let mut triangulate = two_view_request(3);
    triangulate["methods"] = json!(["midpoint", "l2"]);
    let reconstruction = json!({
        "cameras": [{"intrinsics": camera(0)["intrinsics"]}, {"intrinsics": camera(1)["intrinsics"]}],
        "tracks": two_view_request(8)["points"],
        "methods": ["midpoint"],
    });
    let views: Vec<Value> = [0, 1]
        .map(|i: i32| {
            json!({"name": format!("v{i}"),
                   "intrinsics": {"fx": 100, "fy": 100, "cx": 50, "cy": 40},
                   "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                   "translation": [-i, 0, 0], "center": [i, 0, 0]})
        })
        .to_vec();
    let dataset = json!({
        "dataset": {
            "format": "trilab-dataset/1", "id": "fuzzed", "name": "Toy", "description": "a rig",
            "citation": "none",
            "provenance": {"source": "made up", "detector": "none", "matching": "none",
                           "verification": "none", "tracks": "none",
                           "reference_points": "exact", "built_by": "test", "report": {}},
            "image_size": [100, 80],
            "views": views},
        "tracks": {"format": "trilab-dataset/1", "dataset": "fuzzed",
                   "tracks": [{"point": [0.5, 0, 10], "observations": [[0, 55, 40], [1, 45, 40]]}]}
    });
    vec![
        ("/v1/triangulate", triangulate.clone()),
        ("/v1/triangulations", triangulate),
        (
            "/v1/experiments",
            json!({"preset": "fig3-position", "trials": 2}),
        ),
        ("/v1/reconstructions", reconstruction),
        ("/v1/datasets", dataset),
    ]
}

/// Checks one answer: no 5xx, a problem document for every error.
async fn check(response: reqwest::Response, what: &str) {
    let status = response.status().as_u16();
    assert!(status < 500, "{what}: {status} {:?}", response.text().await);
    if status >= 400 {
        let content_type = response.headers()["content-type"]
            .to_str()
            .unwrap()
            .to_owned();
        let body: Value = response.json().await.expect("a JSON error body");
        assert_eq!(content_type, "application/problem+json", "{what}: {body}");
        assert_eq!(body["status"], status, "{what}: {body}");
        assert!(
            body["type"]
                .as_str()
                .is_some_and(|t| t.starts_with("/problems/"))
        );
        assert!(
            body["detail"].as_str().is_some_and(|d| !d.is_empty()),
            "{what}: {body}"
        );
    }
}

async fn fuzzed_app() -> TestApp {
    TestApp::spawn_with(Store::File, |c| {
        c.workers = 0;
        c.limits.max_trials_per_sweep = 50;
        c.limits.max_points = 200;
        c.limits.max_queued_jobs = 100_000;
        c.limits.triangulate_time_budget = Duration::from_secs(5);
    })
    .await
}

#[tokio::test]
async fn every_post_body_answers_arbitrary_bytes_json_and_mutations_with_a_problem() {
    let app = fuzzed_app().await;
    let mut runner = runner();
    let n = cases();
    let bytes = proptest::collection::vec(any::<u8>(), 0..600);
    let mut tried = 0;
    for (path, valid) in targets() {
        let valid_text = serde_json::to_vec(&valid).unwrap();
        for _ in 0..n {
            // Arbitrary bytes, and the valid body with bytes spliced in.
            let noise = draw(&mut runner, &bytes);
            let at = draw(&mut runner, &(0..=valid_text.len()));
            let mut spliced = valid_text.clone();
            spliced.splice(at..at, noise.iter().copied());
            for body in [noise, spliced] {
                let response = app
                    .post_raw(path, Some("application/json"), body.clone())
                    .await;
                check(
                    response,
                    &format!("{path} {:?}", String::from_utf8_lossy(&body)),
                )
                .await;
                tried += 1;
            }
            // Arbitrary JSON, and the valid body with one subtree replaced.
            let arbitrary = draw(&mut runner, &any_json());
            let index = draw(&mut runner, &any::<prop::sample::Index>());
            let replacement = draw(&mut runner, &any_json());
            for body in [arbitrary, mutated(&valid, index, replacement)] {
                let response = app.request(reqwest::Method::POST, path, Some(&body)).await;
                check(response, &format!("{path} {body}")).await;
                tried += 1;
            }
        }
    }
    println!("api fuzz: {tried} request bodies, no 5xx");
}

#[tokio::test]
async fn every_query_and_path_id_answers_with_a_problem_or_a_result() {
    let app = fuzzed_app().await;
    let submitted: Value = app
        .post_triangulations(&two_view_request(3))
        .await
        .json()
        .await
        .unwrap();
    let job = submitted["id"].as_str().unwrap().to_owned();
    let mut runner = runner();
    let value = prop_oneof![word(), "[0-9-]{0,6}", ".{0,8}"];
    let query = proptest::collection::vec(
        (
            proptest::sample::select(
                &["kind", "status", "limit", "offset", "format", "method", "x"][..],
            ),
            value,
        ),
        0..4,
    );
    let id = prop_oneof![Just(job.clone()), "[0-9a-f-]{0,40}", "[^/?#]{1,12}"];
    let mut tried = 0;
    for _ in 0..cases() * 5 {
        let pairs = draw(&mut runner, &query);
        let query = serde_urlencoded::to_string(&pairs).unwrap();
        let id = draw(&mut runner, &id);
        let id = urlencode(&id);
        for path in [
            format!("/v1/jobs?{query}"),
            format!("/v1/jobs/{id}?{query}"),
            format!("/v1/jobs/{id}/result?{query}"),
            format!("/v1/jobs/{id}/figures/{id}.svg"),
            format!("/v1/jobs/{id}/report"),
            format!("/v1/datasets/{id}"),
            format!("/v1/experiments/presets?{query}"),
        ] {
            let response = app.request(reqwest::Method::GET, &path, None).await;
            check(response, &path).await;
            tried += 1;
        }
        let body = two_view_request(2);
        let path = format!("/v1/triangulate?{query}");
        let response = app.request(reqwest::Method::POST, &path, Some(&body)).await;
        check(response, &path).await;
        tried += 1;
    }
    println!("api fuzz: {tried} queries and path ids, no 5xx");
}

/// Percent-encodes everything but unreserved characters, so that any string is one path
/// segment.
fn urlencode(text: &str) -> String {
    text.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}
