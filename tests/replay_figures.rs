//! The figure-replaying client: every paper-figure preset submitted through the HTTP API,
//! followed to its end (event stream and polling), its result validated against the
//! OpenAPI schema, its figures fetched and checked, and the paper's claims asserted as
//! trilab measures them (see docs/reproduction.md).

mod common;

use std::collections::BTreeMap;

use common::app::{Store, TestApp};
use serde_json::{Value, json};
use trilab::experiments::ExperimentResult;

/// One preset replayed through the API.
struct Replayed {
    id: String,
    result: ExperimentResult,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_contrasted_preset_replays_through_the_api_and_measures_the_reports_claims() {
    let app = TestApp::spawn(Store::File).await;
    let openapi: Value = app.get_openapi().await.json().await.expect("openapi json");
    let validator = result_validator(&openapi);
    let presets: Value = app
        .get_experiment_presets()
        .await
        .json()
        .await
        .expect("presets json");
    let presets = presets.as_array().expect("a list of presets");
    let recorded = claims::recorded();
    let contrasted = claims::contrasted(&recorded);
    let figure_presets: Vec<&Value> = presets
        .iter()
        .filter(|p| {
            p["paper"] == json!(true)
                || p["id"]
                    .as_str()
                    .is_some_and(|id| contrasted.iter().any(|c| c == id))
        })
        .collect();
    let figures: Vec<u64> = figure_presets
        .iter()
        .filter_map(|p| p["figure"].as_u64())
        .collect();
    for figure in 3..=11 {
        assert!(
            figures.contains(&figure),
            "no preset replays figure {figure}"
        );
    }
    let mut replayed = BTreeMap::new();
    for preset in figure_presets {
        let run = replay(&app, preset, &validator).await;
        replayed.insert(run.id.clone(), run);
    }
    claims::check(&replayed, &recorded);
}

/// Submits a preset, follows it, fetches and checks its result and figures.
async fn replay(app: &TestApp, preset: &Value, validator: &jsonschema::Validator) -> Replayed {
    let id = preset["id"].as_str().expect("preset id").to_owned();
    let response = app.post_experiments(&json!({ "preset": id })).await;
    assert_eq!(response.status(), 202, "{id} is accepted");
    let location = response.headers()["location"]
        .to_str()
        .expect("location")
        .to_owned();
    let job: Value = response.json().await.expect("job json");
    let job_id = job["id"].as_str().expect("job id").to_owned();
    assert_eq!(location, format!("/v1/jobs/{job_id}"));

    // The event stream reports progress until the job ends; polling agrees with it.
    let events = app.get_job_events(&job_id).await;
    let done: Vec<u64> = events
        .iter()
        .filter_map(|(_, data)| data["progress"]["done"].as_u64())
        .collect();
    assert!(!done.is_empty(), "{id}: the event stream carries progress");
    assert!(
        done.windows(2).all(|w| w[0] <= w[1]),
        "{id}: progress never goes back"
    );
    let job = app.wait_until_finished(&job_id).await;
    assert_eq!(job["status"], "succeeded", "{id}: {job}");
    assert_eq!(
        job["progress"]["done"], job["progress"]["total"],
        "{id}: progress complete"
    );

    let result: Value = app
        .get_job_result(&job_id)
        .await
        .json()
        .await
        .expect("result json");
    let errors: Vec<String> = validator
        .iter_errors(&result)
        .map(|e| format!("{e} at {}", e.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "{id}: result does not match the ExperimentResult schema: {errors:?}"
    );
    let result: ExperimentResult = serde_json::from_value(result).expect("result deserialises");

    let figures: Value = app
        .get_job_figures(&job_id)
        .await
        .json()
        .await
        .expect("figures json");
    let figures = figures.as_array().expect("a list of figures");
    assert!(!figures.is_empty(), "{id}: draws at least one figure");
    for figure in figures {
        let name = figure["name"].as_str().expect("figure name");
        let response = app.get_job_figure(&job_id, name).await;
        assert_eq!(response.status(), 200, "{id}/{name}");
        let svg = response.text().await.expect("svg text");
        let document = roxmltree::Document::parse(&svg)
            .unwrap_or_else(|e| panic!("{id}/{name} is not well-formed XML: {e}"));
        assert_eq!(
            document.root_element().tag_name().name(),
            "svg",
            "{id}/{name}"
        );
        let text: String = document
            .descendants()
            .filter_map(|n| n.text())
            .collect::<Vec<_>>()
            .join(" ");
        if name != "scene" {
            for method in &result.methods {
                assert!(
                    text.contains(method.as_str()),
                    "{id}/{name} does not name method {method}"
                );
            }
        }
        if name == preset["figure_name"].as_str().unwrap_or_default() {
            let path = std::path::Path::new("docs/reproduction").join(format!("{id}.svg"));
            let committed = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e} (run `trilab report`)", path.display()));
            assert!(
                committed == svg,
                "{id}: the figure served differs from {} (run `trilab report`)",
                path.display()
            );
        }
    }
    Replayed { id, result }
}

/// A validator of `ExperimentResult` documents from the served OpenAPI spec.
fn result_validator(openapi: &Value) -> jsonschema::Validator {
    assert!(
        openapi["components"]["schemas"]["ExperimentResult"].is_object(),
        "the OpenAPI spec publishes the ExperimentResult schema"
    );
    let schema = json!({
        "$ref": "#/components/schemas/ExperimentResult",
        "components": openapi["components"],
    });
    jsonschema::validator_for(&schema).expect("the ExperimentResult schema compiles")
}

/// The claims measured on what the API returned are the ones docs/reproduction.md states
/// (its data: docs/reproduction/claims.json, written by `trilab report`). Every contrast's
/// first-seed comparison is recomputed from the replayed results and must equal the
/// recorded one; a finding is asserted only where the report calls it stable, and the
/// others must be reported as unstable.
mod claims {
    use trilab::experiments::claims::{Results, STABLE_SEEDS, measure};
    use trilab::experiments::{Reproduction, paper_claims, presets};

    use super::*;

    /// The committed measurement of the report.
    pub fn recorded() -> Reproduction {
        let path = "docs/reproduction/claims.json";
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{path}: {e} (run `trilab report`)"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    /// The presets any claim contrasts.
    pub fn contrasted(recorded: &Reproduction) -> Vec<String> {
        let mut ids: Vec<String> = recorded
            .claims
            .iter()
            .flat_map(|c| &c.rows)
            .map(|r| r.contrast.preset.clone())
            .collect();
        ids.sort();
        ids.dedup();
        ids
    }

    pub fn check(replayed: &BTreeMap<String, Replayed>, recorded: &Reproduction) {
        let claims: Vec<_> = recorded.claims.iter().map(|c| c.claim.clone()).collect();
        assert_eq!(
            claims,
            paper_claims(&presets()),
            "docs/reproduction/claims.json holds other claims than trilab measures (run `trilab report`)"
        );
        let seed = recorded.seeds[0];
        let results: Results = replayed
            .iter()
            .map(|(id, r)| ((id.clone(), seed), r.result.clone()))
            .collect();
        let measured = measure(&claims, &results, &[seed]).expect("every contrast measures");
        let report = std::fs::read_to_string("docs/reproduction.md").expect("the report page");
        for (claim, recorded_claim) in measured.iter().zip(&recorded.claims) {
            for (row, recorded_row) in claim.rows.iter().zip(&recorded_claim.rows) {
                let name = format!(
                    "{} {} {} vs {}",
                    row.contrast.preset,
                    row.contrast.configuration,
                    row.contrast.first,
                    row.contrast.second
                );
                assert_eq!(
                    row.comparisons, recorded_row.comparisons,
                    "{}: {name}: the API's results give other statistics than the report's",
                    claim.claim.id
                );
                let agreeing = recorded_row
                    .findings
                    .iter()
                    .filter(|f| **f == recorded_row.finding)
                    .count();
                assert_eq!(agreeing, recorded_row.agreeing, "{name}");
                if recorded_row.stable {
                    assert!(agreeing >= STABLE_SEEDS, "{name}");
                    assert_eq!(
                        row.findings[0], recorded_row.findings[0],
                        "{}: {name}: measured through the API, the finding differs from the report's",
                        claim.claim.id
                    );
                } else {
                    assert!(
                        report.contains(&format!(
                            "{}/{}, unstable",
                            recorded_row.agreeing,
                            recorded.seeds.len()
                        )),
                        "{name}: an unstable finding is reported as such"
                    );
                }
            }
        }
    }
}
