//! `POST /v1/reconstructions` with `options.bundle_adjustment`: each method's points and
//! the estimated cameras refined together, evaluated before and after, and every rejected
//! adjustment option a 422 at its pointer.

use serde_json::{Value, json};

use crate::common::app::{Store, TestApp, problem};
use crate::reconstructions::{body, run, seeded_scene, with};

crate::on_each_store!(
    adjustment_lowers_the_cost_and_the_error_on_noisy_pixels,
    a_noise_free_scene_stays_exact_after_adjustment,
    invalid_adjustment_options_are_422_with_the_field_pointer,
);

fn number(value: &Value, pointer: &str) -> f64 {
    value
        .pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("{pointer}: {value}"))
}

async fn adjustment_lowers_the_cost_and_the_error_on_noisy_pixels(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(3, 3, 80, 1.0);
    let request = body(
        &scene,
        &["midpoint", "l2"],
        json!({"estimation": "all_points", "bundle_adjustment": {}}),
    );
    let (job, result) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    // 3 pairs, the viewing graph, 2 methods triangulated, evaluated and adjusted.
    assert_eq!(job["progress"]["done"], 10, "{job}");
    let mut final_costs = Vec::new();
    for method in result["results"].as_array().unwrap() {
        let name = &method["method"];
        let adjustment = &method["adjustment"];
        let initial = number(adjustment, "/bundle_adjustment/initial_cost");
        let last = number(adjustment, "/bundle_adjustment/final_cost");
        assert!(last < initial, "{name}: cost {initial} -> {last}");
        assert!(number(adjustment, "/bundle_adjustment/iterations") >= 1.0);
        let termination = adjustment["bundle_adjustment"]["termination"]
            .as_str()
            .unwrap();
        assert!(
            termination.starts_with("converged_"),
            "{name}: {termination}"
        );
        let before = number(adjustment, "/evaluation_before/stats/mean");
        let after = number(adjustment, "/evaluation_after/stats/mean");
        assert_eq!(before, number(method, "/evaluation/stats/mean"));
        assert!(after <= before, "{name}: mean error {before} -> {after}");
        assert_eq!(adjustment["points"].as_array().unwrap().len(), 80);
        assert_eq!(adjustment["points"][0]["id"], "t0");
        assert_eq!(adjustment["points_behind_camera"], json!([]));
        assert_eq!(adjustment["cameras"].as_array().unwrap().len(), 3);
        // Camera 0 is the gauge: it does not move.
        assert_eq!(adjustment["cameras"][0], result["cameras"][0]);
        assert!(adjustment["camera_errors"].as_array().is_some());
        final_costs.push(last);
    }
    // Both starts reach the same least-squares minimum.
    let (a, b) = (final_costs[0], final_costs[1]);
    assert!((a - b).abs() <= 1e-6 * a, "final costs {a} and {b}");
    // Without the option there is no adjustment in the result.
    let plain = with(&request, "/options", json!({"estimation": "all_points"}));
    let (job, result) = run(&app, &plain).await;
    assert_eq!(job["progress"]["done"], 8, "{job}");
    for method in result["results"].as_array().unwrap() {
        assert!(method.get("adjustment").is_none(), "{method}");
    }
}

async fn a_noise_free_scene_stays_exact_after_adjustment(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(1, 4, 40, 0.0);
    let request = body(
        &scene,
        &["midpoint"],
        json!({"bundle_adjustment": {"loss": "huber", "loss_scale_px": 2.0, "refine_intrinsics": true, "max_iterations": 20}}),
    );
    let (job, result) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let adjustment = &result["results"][0]["adjustment"];
    assert!(
        number(adjustment, "/bundle_adjustment/final_cost") < 1e-12,
        "{adjustment}"
    );
    assert!(
        number(adjustment, "/evaluation_after/stats/max") < 1e-6,
        "{adjustment}"
    );
    for (camera, given) in adjustment["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .zip(request["cameras"].as_array().unwrap())
    {
        let fx = number(camera, "/intrinsics/fx");
        assert!(
            (fx - number(given, "/intrinsics/fx")).abs() < 1e-6 * fx,
            "{camera}"
        );
    }
}

async fn invalid_adjustment_options_are_422_with_the_field_pointer(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let scene = seeded_scene(5, 3, 12, 0.0);
    let good = body(&scene, &["midpoint"], json!({}));
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            json!({"bundle_adjustment": {"loss_scale_px": 2.0}}),
            "/options/bundle_adjustment/loss_scale_px",
            "only used with loss huber or cauchy, not squared",
        ),
        (
            json!({"bundle_adjustment": {"loss": "cauchy", "loss_scale_px": -1.0}}),
            "/options/bundle_adjustment/loss_scale_px",
            "must be a positive number of pixels, got -1",
        ),
        (
            json!({"bundle_adjustment": {"max_iterations": 0}}),
            "/options/bundle_adjustment/max_iterations",
            "must be between 1 and 1000, got 0",
        ),
        (
            json!({"bundle_adjustment": {"loss": "tukey"}}),
            "/options/bundle_adjustment/loss",
            "unknown variant `tukey`",
        ),
        (
            json!({"bundle_adjustment": {"refine_intrinsics": "yes"}}),
            "/options/bundle_adjustment/refine_intrinsics",
            "invalid type",
        ),
        (
            json!({"bundle_adjustment": {"damping": 1.0}}),
            "/options/bundle_adjustment/damping",
            "unknown field `damping`",
        ),
    ];
    for (options, pointer, detail) in cases {
        let request = with(&good, "/options", options);
        let body = problem(app.post_reconstructions(&request).await, 422).await;
        assert_eq!(body["pointer"], pointer, "{body}");
        assert!(
            body["detail"].as_str().unwrap().contains(detail),
            "{pointer}: {body}"
        );
    }
    let jobs: Value = app.get_jobs("").await.json().await.unwrap();
    assert_eq!(jobs["total"], 0, "no invalid request became a job");
}
