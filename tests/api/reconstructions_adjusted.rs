//! `POST /v1/reconstructions` with `options.bundle_adjustment`: each method's points and
//! the estimated cameras refined together, evaluated before and after, and every rejected
//! adjustment option a 422 at its pointer; `trilab reconstruct` gives the job's result.

use serde_json::{Value, json};

use crate::common::app::{Store, TestApp, problem};
use crate::reconstructions::{body, run, seeded_scene, with};

crate::on_each_store!(
    adjustment_lowers_the_cost_and_the_error_on_noisy_pixels,
    a_noise_free_scene_stays_exact_after_adjustment,
    adjusted_points_carry_covariances_scaled_by_the_pixel_noise,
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

/// The covariances of every adjusted point, row-major.
fn covariances(adjustment: &Value) -> Vec<[[f64; 3]; 3]> {
    adjustment["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|point| serde_json::from_value(point["covariance"].clone()).expect("a 3x3 matrix"))
        .collect()
}

async fn adjusted_points_carry_covariances_scaled_by_the_pixel_noise(store: Store) {
    let app = TestApp::spawn(store).await;
    // Gaussian pixel noise of 1 px per coordinate.
    let scene = seeded_scene(7, 3, 80, 1.0);
    let estimated = body(
        &scene,
        &["midpoint"],
        json!({"estimation": "all_points", "bundle_adjustment": {"covariance": true}}),
    );
    let (job, result) = run(&app, &estimated).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let adjustment = &result["results"][0]["adjustment"];
    assert!(adjustment.get("covariance_error").is_none(), "{adjustment}");
    // sqrt(cost / (residuals - parameters)), with up to 480 residuals and about 250
    // parameters: within four of its standard deviations (about 0.05) of the true 1 px.
    let sigma = number(adjustment, "/covariance_pixel_sigma_px");
    assert!((0.8..1.2).contains(&sigma), "estimated pixel noise {sigma}");
    let found = covariances(adjustment);
    assert_eq!(found.len(), 80);
    for c in &found {
        let m = nalgebra::Matrix3::from_fn(|r, k| c[r][k]);
        assert!((m - m.transpose()).norm() <= 1e-12 * m.norm(), "{m}");
        let eigen = m.symmetric_eigen().eigenvalues;
        assert!(eigen.min() > 0.0, "not positive definite: {m}");
    }
    // A given pixel noise replaces the estimate: the covariances scale with its square.
    let given = with(
        &estimated,
        "/options/bundle_adjustment",
        json!({"covariance": true, "pixel_sigma_px": 2.0}),
    );
    let (_, result) = run(&app, &given).await;
    let adjustment = &result["results"][0]["adjustment"];
    assert_eq!(number(adjustment, "/covariance_pixel_sigma_px"), 2.0);
    for (a, b) in found.iter().zip(covariances(adjustment)) {
        for r in 0..3 {
            for k in 0..3 {
                let expected = a[r][k] * 4.0 / (sigma * sigma);
                assert!(
                    (b[r][k] - expected).abs()
                        <= 1e-9 * a[r][r].max(a[k][k]) * 4.0 / (sigma * sigma),
                    "{b:?} against {a:?} scaled"
                );
            }
        }
    }
    // Without the option the points hold no covariance.
    let plain = with(&estimated, "/options/bundle_adjustment", json!({}));
    let (_, result) = run(&app, &plain).await;
    let adjustment = &result["results"][0]["adjustment"];
    assert!(
        adjustment["points"][0].get("covariance").is_none(),
        "{adjustment}"
    );
    assert!(adjustment.get("covariance_pixel_sigma_px").is_none());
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
            json!({"bundle_adjustment": {"pixel_sigma_px": 1.0}}),
            "/options/bundle_adjustment/pixel_sigma_px",
            "only used with covariance: true",
        ),
        (
            json!({"bundle_adjustment": {"covariance": true, "pixel_sigma_px": 0.0}}),
            "/options/bundle_adjustment/pixel_sigma_px",
            "must be a positive number of pixels, got 0",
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

fn trilab(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("trilab runs")
}

#[tokio::test]
async fn the_cli_reconstructs_a_request_file_as_the_job_does() {
    let app = TestApp::spawn(Store::File).await;
    let scene = seeded_scene(2, 3, 30, 1.0);
    let request = body(
        &scene,
        &["midpoint", "l2"],
        json!({"estimation": "all_points", "bundle_adjustment": {}}),
    );
    let (job, expected) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.json");
    std::fs::write(&path, request.to_string()).unwrap();
    let figures = dir.path().join("figures");
    let output = trilab(&[
        "reconstruct",
        path.to_str().unwrap(),
        "--quiet",
        "--figures-dir",
        figures.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let got: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(got, expected);
    let mut written: Vec<String> = std::fs::read_dir(&figures)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .collect();
    written.sort();
    let mut served: Vec<String> = job["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|name| format!("{}.svg", name.as_str().unwrap()))
        .collect();
    served.sort();
    assert!(!served.is_empty(), "{job}");
    assert_eq!(written, served);
    // A rejected request names the file and the field, as the 422 does.
    let bad = with(
        &request,
        "/options/bundle_adjustment",
        json!({"max_iterations": 0}),
    );
    std::fs::write(&path, bad.to_string()).unwrap();
    let output = trilab(&["reconstruct", path.to_str().unwrap(), "--quiet"]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&format!(
            "{}: /options/bundle_adjustment/max_iterations: ",
            path.display()
        )),
        "{stderr}"
    );
}
