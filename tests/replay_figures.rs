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
async fn every_paper_figure_replays_through_the_api_and_the_claims_hold_as_measured() {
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
    let figure_presets: Vec<&Value> = presets
        .iter()
        .filter(|p| {
            p["paper"] == json!(true)
                || p["id"] == "fig3-position-pixel-only"
                || p["id"]
                    .as_str()
                    .is_some_and(|id| id.ends_with("-uncertainty-calibrated"))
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
    claims::check(&replayed);
    claims::check_control(&replayed);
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

/// The paper's claims, asserted as trilab measures them (docs/reproduction.md discusses
/// each). A comparison is asserted only where the measurement is clear: a pooled paired
/// lead beyond 2.5 standard errors ("better"), or within 1.5 ("tie"); the band between is
/// reported in the document, not asserted.
mod claims {
    use super::*;

    #[derive(Debug, PartialEq)]
    enum Verdict {
        /// The first method's mean error is lower, by more than 2.5 standard errors.
        FirstBetter,
        /// Within 1.5 standard errors.
        Tie,
        /// The second method is better by more than 2.5 standard errors.
        SecondBetter,
    }
    use Verdict::*;

    /// The lead of `a` over `b` (mean of `e_b - e_a` summed over the configuration's levels,
    /// trials paired) in units of its standard error.
    fn z(result: &ExperimentResult, configuration: &str, a: &str, b: &str) -> f64 {
        let (mut lead, mut variance) = (0.0, 0.0);
        for sa in result
            .series
            .iter()
            .filter(|s| s.configuration == configuration && s.method == a)
        {
            let sb = result
                .find(configuration, sa.level, b)
                .unwrap_or_else(|| panic!("{b} at {}", sa.level));
            let d: Vec<f64> = sa
                .values
                .iter()
                .zip(&sb.values)
                .filter_map(|(x, y)| Some((*y)? - (*x)?))
                .collect();
            let n = d.len() as f64;
            let mean = d.iter().sum::<f64>() / n;
            lead += mean;
            variance += d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n;
        }
        lead / variance.sqrt()
    }

    fn verdict(
        replayed: &BTreeMap<String, Replayed>,
        preset: &str,
        configuration: &str,
        a: &str,
        b: &str,
    ) -> (Option<Verdict>, f64) {
        let result = &replayed
            .get(preset)
            .unwrap_or_else(|| panic!("{preset} was replayed"))
            .result;
        let z = z(result, configuration, a, b);
        let verdict = if z > 2.5 {
            Some(FirstBetter)
        } else if z < -2.5 {
            Some(SecondBetter)
        } else if z.abs() < 1.5 {
            Some(Tie)
        } else {
            None
        };
        (verdict, z)
    }

    fn expect(
        replayed: &BTreeMap<String, Replayed>,
        preset: &str,
        configuration: &str,
        a: &str,
        b: &str,
        expected: Verdict,
    ) {
        let (verdict, z) = verdict(replayed, preset, configuration, a, b);
        assert_eq!(
            verdict,
            Some(expected),
            "{preset} {configuration}: {a} vs {b} measured a lead of {z:+.2} standard errors; update docs/reproduction.md if the measurement changed"
        );
    }

    pub fn check(replayed: &BTreeMap<String, Replayed>) {
        // Claim 1 (figs 3-5, camera-pose noise): mid-point best, L2 not. Measured: mid-point
        // beats L2 where the rays are nearly collinear (conf2) and, for distances and
        // angles, in conf3; elsewhere the two tie.
        expect(replayed, "fig3-position", "conf1", "midpoint", "l2", Tie);
        expect(
            replayed,
            "fig3-position",
            "conf2",
            "midpoint",
            "l2",
            FirstBetter,
        );
        expect(replayed, "fig3-position", "conf3", "midpoint", "l2", Tie);
        expect(
            replayed,
            "fig3-position",
            "conf2",
            "midpoint",
            "irmp",
            FirstBetter,
        );
        expect(replayed, "fig3-position", "conf3", "midpoint", "irmp", Tie);
        expect(replayed, "fig4-distance", "conf1", "midpoint", "l2", Tie);
        expect(
            replayed,
            "fig4-distance",
            "conf2",
            "midpoint",
            "l2",
            FirstBetter,
        );
        expect(
            replayed,
            "fig4-distance",
            "conf3",
            "midpoint",
            "l2",
            FirstBetter,
        );
        expect(replayed, "fig5-angle", "conf2", "midpoint", "l2", Tie);
        expect(
            replayed,
            "fig5-angle",
            "conf3",
            "midpoint",
            "l2",
            FirstBetter,
        );
        // L1 reprojection and angular L1 lose to mid-point in every configuration of fig 3.
        for conf in ["conf1", "conf2", "conf3"] {
            for other in ["l1", "angular-l1"] {
                let (verdict, z) = verdict(replayed, "fig3-position", conf, "midpoint", other);
                assert!(
                    verdict == Some(FirstBetter) || z > 2.0,
                    "fig3 {conf}: midpoint vs {other}: {z:+.2}"
                );
            }
        }

        // Claim 2 (figs 8, 11, full synthetic reconstruction): mid-point lowest mean error.
        // Measured: a tie with L2 and irmp for two cameras; decisive over L2 for three.
        expect(
            replayed,
            "fig8-two-camera-summary",
            "two_camera",
            "midpoint",
            "l2",
            Tie,
        );
        expect(
            replayed,
            "fig8-two-camera-summary",
            "two_camera",
            "midpoint",
            "irmp",
            Tie,
        );
        expect(
            replayed,
            "fig11-three-camera-summary",
            "three_camera",
            "midpoint",
            "l2",
            FirstBetter,
        );
        expect(
            replayed,
            "fig11-three-camera-summary",
            "three_camera",
            "midpoint",
            "dlt",
            Tie,
        );

        // Beyond the paper: the uncertainty method told the pipeline's pose noise
        // (calibrated on a pilot). Measured: a tie with mid-point for two cameras; for three,
        // rare huge errors make its mean decisively worse than mid-point's.
        expect(
            replayed,
            "fig8-two-camera-summary-uncertainty-calibrated",
            "two_camera",
            "uncertainty",
            "midpoint",
            Tie,
        );
        expect(
            replayed,
            "fig11-three-camera-summary-uncertainty-calibrated",
            "three_camera",
            "midpoint",
            "uncertainty",
            FirstBetter,
        );

        // Claim 3 (figs 12-14, Fountain-P11): mid-point lowest mean error everywhere.
        // Measured: over all pairs and all triples mid-point and L2 tie.
        if replayed.contains_key("fig13-fountain-two-view-summary") {
            expect(
                replayed,
                "fig13-fountain-two-view-summary",
                "all",
                "midpoint",
                "l2",
                Tie,
            );
            expect(
                replayed,
                "fig14-fountain-three-view-summary",
                "all",
                "midpoint",
                "l2",
                Tie,
            );
        }
    }

    /// Claim 4, the control (Hartley & Sturm): exact cameras, pixel noise only, L2 at least
    /// as good as mid-point. Measured on the pixel-only variant of fig 3: L2 decisively
    /// better in conf3, a tie in conf1, and mid-point better in conf2, where the nearly
    /// collinear rays give L2 rare but huge errors (the mean is dominated by them).
    pub fn check_control(replayed: &BTreeMap<String, Replayed>) {
        expect(
            replayed,
            "fig3-position-pixel-only",
            "conf1",
            "l2",
            "midpoint",
            Tie,
        );
        expect(
            replayed,
            "fig3-position-pixel-only",
            "conf2",
            "l2",
            "midpoint",
            SecondBetter,
        );
        expect(
            replayed,
            "fig3-position-pixel-only",
            "conf3",
            "l2",
            "midpoint",
            FirstBetter,
        );
    }
}
