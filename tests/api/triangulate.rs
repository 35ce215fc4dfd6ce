//! `POST /v1/triangulate`: exact points come back, cameras are accepted in every form,
//! parallel rays are reported, limits hold, every rejection points at the offending field,
//! and large bodies give what their points give one by one.

use serde_json::{Value, json};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::{IDENTITY, camera, point, two_view_request};

crate::on_each_store!(
    triangulate_recovers_exact_points_with_ids_and_diagnostics,
    triangulate_accepts_projection_matrices_and_translations,
    triangulate_reports_parallel_rays_as_low_parallax_without_position,
    triangulate_rejects_a_rotation_with_negative_determinant,
    triangulate_points_at_the_offending_field,
    triangulate_enforces_the_configured_limits,
    an_empty_point_list_is_422_at_points_on_both_endpoints,
    triangulate_turns_away_requests_over_the_budget_of_points_in_flight,
    triangulate_points_at_the_offending_field_of_large_bodies,
    triangulate_large_bodies_like_their_points_one_by_one,
);

/// Exact pixels and midpoint: the points come back to rounding error.
const EXACT_TOLERANCE: f64 = 1e-9;

async fn triangulate_recovers_exact_points_with_ids_and_diagnostics(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app.post_triangulate(&two_view_request(20)).await;
    assert_eq!(response.status(), 200);
    let body: Value = response.json().await.unwrap();
    let result = &body["results"][0];
    assert_eq!(result["method"], "midpoint");
    for (i, p) in result["points"].as_array().unwrap().iter().enumerate() {
        assert_eq!(p["id"], format!("p{i}"));
        assert_eq!(p["status"], "ok");
        let position: Vec<f64> = serde_json::from_value(p["position"].clone()).unwrap();
        let truth = point(i);
        for k in 0..3 {
            assert!(
                (position[k] - truth[k]).abs() < EXACT_TOLERANCE,
                "point {i}: {position:?} vs {truth:?}"
            );
        }
        let depths: Vec<f64> = serde_json::from_value(p["depths"].clone()).unwrap();
        assert!((depths[0] - (truth[2] + 5.0)).abs() < EXACT_TOLERANCE);
        assert!(p["reprojection_errors_px"][1].as_f64().unwrap() < 1e-6);
        assert!(p["parallax_deg"].as_f64().unwrap() > 1.0);
    }
    assert_eq!(result["summary"]["points"], 20);
    assert_eq!(result["summary"]["ok"], 20);
}

async fn triangulate_accepts_projection_matrices_and_translations(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(3);
    // Camera 0 as P = K [I | t] with t = -c = (0, 0, 5); camera 1 with its translation.
    body["cameras"][0] = json!({"projection": [[300.0, 0.0, 320.0, 1600.0], [0.0, 300.0, 240.0, 1200.0], [0.0, 0.0, 1.0, 5.0]]});
    body["cameras"][1] = json!({"id": "cam1", "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
                                "rotation": IDENTITY, "translation": [-1.0, 0.0, 5.0]});
    let body: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let position: Vec<f64> =
        serde_json::from_value(body["results"][0]["points"][2]["position"].clone()).unwrap();
    let truth = point(2);
    assert!(
        (0..3).all(|k| (position[k] - truth[k]).abs() < EXACT_TOLERANCE),
        "{position:?}"
    );
}

async fn triangulate_reports_parallel_rays_as_low_parallax_without_position(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = json!({"cameras": [camera(0), camera(1)], "points": [{"observations": [
        {"camera": 0, "pixel": [320.0, 240.0]}, {"camera": 1, "pixel": [320.0, 240.0]}]}]});
    let body: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let p = &body["results"][0]["points"][0];
    assert_eq!(
        (p["status"].as_str(), &p["position"]),
        (Some("low_parallax"), &Value::Null)
    );
    assert_eq!(body["results"][0]["summary"]["low_parallax"], 1);
}

async fn triangulate_rejects_a_rotation_with_negative_determinant(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(1);
    body["cameras"][1]["rotation"] = json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
    let problem = problem(app.post_triangulate(&body).await, 422).await;
    assert_eq!(problem["pointer"], "/cameras/1/rotation");
    assert_eq!(problem["detail"], "not a rotation: det = -1.000");
    assert_eq!(problem["type"], "/problems/invalid-camera");
}

async fn triangulate_points_at_the_offending_field(store: Store) {
    let app = TestApp::spawn(store).await;
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            Box::new(|b| b["cameras"][0]["intrinsics"]["fx"] = json!(-3.0)),
            "/cameras/0/intrinsics",
            "focal lengths must be positive",
        ),
        (
            Box::new(|b| b["cameras"][1]["rotation"] = json!("x")),
            "/cameras/1/rotation",
            "invalid type: string",
        ),
        (
            Box::new(|b| {
                b["cameras"][1].as_object_mut().unwrap().remove("center");
            }),
            "/cameras/1/translation",
            "missing",
        ),
        (
            Box::new(|b| b["points"][0]["observations"][1]["camera"] = json!(7)),
            "/points/0/observations/1/camera",
            "camera index 7 out of range (there are 2 cameras)",
        ),
        (
            Box::new(|b| b["points"][1]["observations"][1]["camera"] = json!("nope")),
            "/points/1/observations/1/camera",
            "no camera with id 'nope'",
        ),
        (
            Box::new(|b| {
                b["points"][1]["observations"].as_array_mut().unwrap().pop();
            }),
            "/points/1/observations",
            "method midpoint takes 2 or more views, got 1",
        ),
        (
            Box::new(|b| b["methods"] = json!(["l7"])),
            "/methods/0",
            "unknown method 'l7'",
        ),
        (
            Box::new(|b| b["methods"] = json!([])),
            "/methods",
            "give at least one method",
        ),
        (
            Box::new(|b| b["options"] = json!({"tolerance": -1.0})),
            "/options/tolerance",
            "must be in (0, 1)",
        ),
        (
            Box::new(|b| b["cameras"][0]["id"] = json!("cam1")),
            "/cameras/1/id",
            "duplicate camera id 'cam1'",
        ),
        (
            Box::new(|b| {
                b.as_object_mut().unwrap().remove("points");
            }),
            "",
            "missing field `points`",
        ),
    ];
    for (edit, pointer, reason) in cases {
        let mut body = two_view_request(2);
        edit(&mut body);
        // the synchronous endpoint and the job submission check the same things
        for problem in [
            problem(app.post_triangulate(&body).await, 422).await,
            problem(app.post_triangulations(&body).await, 422).await,
        ] {
            assert_eq!(problem["pointer"], pointer, "{problem}");
            assert!(
                problem["detail"].as_str().unwrap().starts_with(reason),
                "{problem}"
            );
        }
    }
}

async fn triangulate_enforces_the_configured_limits(store: Store) {
    let app = TestApp::spawn_with(store, |c| {
        c.limits.max_points = 5;
        c.limits.max_views_per_point = 3;
    })
    .await;
    let problem_points = problem(app.post_triangulate(&two_view_request(6)).await, 422).await;
    assert_eq!(problem_points["pointer"], "/points");
    assert_eq!(problem_points["detail"], "6 points exceed the limit of 5");
    let mut body = two_view_request(1);
    body["cameras"] = json!([camera(0), camera(1), camera(2), camera(3)]);
    let problem_cameras = problem(app.post_triangulate(&body).await, 422).await;
    assert_eq!(problem_cameras["detail"], "4 cameras exceed the limit of 3");
}

async fn an_empty_point_list_is_422_at_points_on_both_endpoints(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let mut body = two_view_request(1);
    body["points"] = json!([]);
    for response in [
        app.post_triangulate(&body).await,
        app.post_triangulations(&body).await,
    ] {
        let empty = problem(response, 422).await;
        assert_eq!(empty["type"], "/problems/invalid-body");
        assert_eq!(empty["pointer"], "/points");
        assert_eq!(empty["detail"], "must hold at least one point");
    }
    let jobs: Value = app.get_jobs("").await.json().await.unwrap();
    assert_eq!(jobs["total"], 0, "the empty request became no job");
}

/// A request in flight holds 6 of a budget of 10 points (held here through the app's budget,
/// as its handler would, so that nothing depends on timing): a second request of 6 points
/// is a 503 with `Retry-After`, counted in `/metrics`; one of 4 fits beside it; once the
/// first ends the 6 fit again; 11 points could never fit and are a 422.
async fn triangulate_turns_away_requests_over_the_budget_of_points_in_flight(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.limits.max_points_in_flight = 10).await;
    let budget = app.budget.clone().unwrap();
    let in_flight = budget.admit(6).unwrap();
    let response = app.post_triangulate(&two_view_request(6)).await;
    assert_eq!(response.headers()["retry-after"], "1");
    let overloaded = problem(response, 503).await;
    assert_eq!(overloaded["type"], "/problems/overloaded");
    assert_eq!(
        overloaded["detail"],
        "6 points would exceed the budget of 10 points in flight, retry in 1 s"
    );
    assert_eq!(
        app.post_triangulate(&two_view_request(4)).await.status(),
        200
    );
    assert_eq!(
        budget.in_flight(),
        6,
        "a finished request returns its points"
    );
    drop(in_flight);
    assert_eq!(
        app.post_triangulate(&two_view_request(6)).await.status(),
        200
    );
    assert_eq!(budget.in_flight(), 0);
    let whole = problem(app.post_triangulate(&two_view_request(11)).await, 422).await;
    assert_eq!(whole["type"], "/problems/limit-exceeded");
    assert_eq!(whole["pointer"], "/points");
    let metrics = app.get_metrics().await.text().await.unwrap();
    assert!(
        metrics.contains("\ntrilab_triangulate_overloaded_total 1\n"),
        "{metrics}"
    );
    assert!(metrics.contains("\ntrilab_triangulate_points_in_flight 0\n"));
}

/// The camera of an observation is an index or an id, nothing else; in a large body (parsed
/// and triangulated in parallel) errors still point at the first offending field.
async fn triangulate_points_at_the_offending_field_of_large_bodies(store: Store) {
    let app = TestApp::spawn(store).await;
    let not_a_camera = "data did not match any variant of untagged enum CameraRef";
    for n in [2, 3000] {
        let last = n - 1;
        type Edit = Box<dyn Fn(&mut Value)>;
        let cases: Vec<(Edit, String, &str)> = vec![
            (
                Box::new(move |b| b["points"][last]["observations"][0]["camera"] = json!(true)),
                format!("/points/{last}/observations/0/camera"),
                not_a_camera,
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][1]["camera"] = json!(-1)),
                format!("/points/{last}/observations/1/camera"),
                not_a_camera,
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][1]["camera"] = json!(0.5)),
                format!("/points/{last}/observations/1/camera"),
                not_a_camera,
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][0]["camera"] = json!([0])),
                format!("/points/{last}/observations/0/camera"),
                not_a_camera,
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][1]["pixel"] = json!("x")),
                format!("/points/{last}/observations/1/pixel"),
                "invalid type: string",
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][1]["pix"] = json!(1)),
                format!("/points/{last}/observations/1/pix"),
                "unknown field `pix`",
            ),
            (
                Box::new(move |b| {
                    b["points"][last / 3]["observations"][1]["pixel"] = json!([1.0]);
                    b["points"][last]["observations"][0]["camera"] = json!(true);
                }),
                format!("/points/{}/observations/1/pixel", last / 3),
                "invalid length 1",
            ),
            (
                Box::new(move |b| b["points"][last]["observations"][1]["camera"] = json!(2)),
                format!("/points/{last}/observations/1/camera"),
                "camera index 2 out of range (there are 2 cameras)",
            ),
        ];
        for (edit, pointer, reason) in cases {
            let mut body = two_view_request(n);
            edit(&mut body);
            let problem = problem(app.post_triangulate(&body).await, 422).await;
            assert_eq!(problem["pointer"], pointer.as_str(), "{n}: {problem}");
            assert!(
                problem["detail"].as_str().unwrap().starts_with(reason),
                "{n}: {problem}"
            );
        }
        let mut truncated = serde_json::to_vec(&two_view_request(n)).unwrap();
        truncated.truncate(truncated.len() - 3);
        let response = app
            .post_raw("/v1/triangulate", Some("application/json"), truncated)
            .await;
        assert_eq!(
            problem(response, 400).await["type"],
            "/problems/malformed-json"
        );
    }
}

/// A request large enough to be parsed, triangulated and serialised in parallel gives, point
/// by point, the document of the same points sent one at a time.
async fn triangulate_large_bodies_like_their_points_one_by_one(store: Store) {
    let app = TestApp::spawn(store).await;
    let n = 3000;
    let whole = two_view_request(n);
    let body: Value = app.post_triangulate(&whole).await.json().await.unwrap();
    let points = body["results"][0]["points"].as_array().unwrap();
    assert_eq!(points.len(), n);
    assert_eq!(body["results"][0]["summary"]["points"], n);
    for i in [0, 1, 2047, 2048, n - 1] {
        let mut one = whole.clone();
        one["points"] = json!([whole["points"][i].clone()]);
        let single: Value = app.post_triangulate(&one).await.json().await.unwrap();
        assert_eq!(points[i], single["results"][0]["points"][0], "point {i}");
    }
}
