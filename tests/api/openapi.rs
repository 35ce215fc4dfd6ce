//! The committed spec matches the code, and documents every error with an example.

use serde_json::Value;

use crate::common::app::{Store, TestApp};

crate::on_each_store!(the_served_spec_is_the_committed_one,);

const COMMITTED: &str = include_str!("../../openapi/openapi.json");

#[test]
fn committed_openapi_matches_the_code() {
    let generated = trilab::api::openapi().to_pretty_json().unwrap() + "\n";
    assert!(
        generated == COMMITTED,
        "openapi/openapi.json is stale: run `cargo run -- openapi -o openapi/openapi.json`"
    );
}

#[test]
fn every_response_has_an_example_and_errors_are_problems() {
    let spec: Value = serde_json::from_str(COMMITTED).unwrap();
    for (path, item) in spec["paths"].as_object().unwrap() {
        for (method, operation) in item.as_object().unwrap() {
            let responses = operation["responses"].as_object().unwrap();
            assert!(responses.contains_key("500"), "{method} {path}");
            for (status, response) in responses {
                let Some(content) = response.get("content").and_then(Value::as_object) else {
                    assert_eq!(status, "204", "{method} {path} {status} has no content");
                    continue;
                };
                for (media, body) in content {
                    let has_example = body.get("example").is_some()
                        || body["schema"].get("$ref").is_some_and(|r| {
                            let name = r.as_str().unwrap().rsplit('/').next().unwrap();
                            spec["components"]["schemas"][name].get("example").is_some()
                        })
                        || body["schema"]["items"].get("$ref").is_some();
                    assert!(
                        has_example,
                        "{method} {path} {status} {media} has no example"
                    );
                    if status.starts_with('4') || status.starts_with('5') {
                        assert_eq!(
                            media, "application/problem+json",
                            "{method} {path} {status}"
                        );
                    }
                }
            }
        }
    }
}

async fn the_served_spec_is_the_committed_one(store: Store) {
    let app = TestApp::spawn(store).await;
    let served: Value = app.get_openapi().await.json().await.unwrap();
    assert_eq!(served, serde_json::from_str::<Value>(COMMITTED).unwrap());
}
