//! `POST /v1/triangulate` with lens models: COLMAP models and OpenCV's distortion form,
//! quaternions and rotation vectors; exact distorted pixels give the true points back, a
//! pixel that cannot be undistorted is a status, every rejection points at its field.

use nalgebra::Vector3;
use serde_json::{Value, json};
use trilab::geometry::{CameraModel, Intrinsics, LensCamera, Pose, rotation};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::point;

crate::on_each_store!(
    triangulate_through_colmap_and_opencv_lenses_recovers_exact_points,
    triangulate_reports_undistortion_failures_per_point,
    triangulate_points_lens_and_rotation_errors_at_their_field,
);

const OPENCV: [f64; 8] = [300.0, 302.0, 320.0, 240.0, -0.28, 0.09, 0.0012, -0.0007];
const DISTORTION: [f64; 5] = [-0.12, 0.03, 0.0004, -0.0003, 0.001];
const QUATERNION: [f64; 4] = [0.9998, 0.0, 0.019998, 0.0];
const RVEC: [f64; 3] = [0.0, -0.02, 0.01];

/// The two cameras of the request as the library builds them: an OPENCV model with a
/// quaternion at centre (0, 0, -5), OpenCV's 5-coefficient form with a rotation vector at
/// centre (1, 0, -5).
fn lens_cameras() -> [LensCamera; 2] {
    let norm = QUATERNION.iter().map(|q| q * q).sum::<f64>().sqrt();
    let q = QUATERNION.map(|c| c / norm);
    let first = LensCamera::new(
        CameraModel::from_colmap("OPENCV", &OPENCV, 640, 480).unwrap(),
        Pose::from_center(
            rotation::from_unit_quaternion(q).unwrap(),
            Vector3::new(0.0, 0.0, -5.0),
        ),
    )
    .unwrap();
    let second = LensCamera::new(
        CameraModel::from_opencv(Intrinsics::new(310.0, 310.0, 322.0, 238.0), &DISTORTION).unwrap(),
        Pose::from_center(
            rotation::from_rotation_vector(RVEC).unwrap(),
            Vector3::new(1.0, 0.0, -5.0),
        ),
    )
    .unwrap();
    [first, second]
}

fn cameras_json() -> Value {
    let norm = QUATERNION.iter().map(|q| q * q).sum::<f64>().sqrt();
    json!([
        {"model": "OPENCV", "params": OPENCV, "width": 640, "height": 480,
         "quaternion": QUATERNION.map(|c| c / norm), "center": [0.0, 0.0, -5.0]},
        {"id": "right", "intrinsics": {"fx": 310.0, "fy": 310.0, "cx": 322.0, "cy": 238.0},
         "distortion": DISTORTION, "rotation_vector": RVEC, "center": [1.0, 0.0, -5.0]}
    ])
}

fn request(points: usize, methods: &[&str]) -> Value {
    let cameras = lens_cameras();
    let points: Vec<Value> = (0..points)
        .map(|i| {
            let p = Vector3::from(point(i));
            let pixels = cameras.map(|c| {
                let px = c.project(&p).unwrap();
                [px.x, px.y]
            });
            json!({"id": format!("p{i}"), "observations": [
                {"camera": 0, "pixel": pixels[0]}, {"camera": "right", "pixel": pixels[1]}
            ]})
        })
        .collect();
    json!({"cameras": cameras_json(), "points": points, "methods": methods})
}

async fn triangulate_through_colmap_and_opencv_lenses_recovers_exact_points(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app
        .post_triangulate(&request(25, &["midpoint", "l2", "dlt"]))
        .await;
    assert_eq!(response.status(), 200);
    let body: Value = response.json().await.unwrap();
    for result in body["results"].as_array().unwrap() {
        assert_eq!(result["summary"]["ok"], 25, "{}", result["method"]);
        for (i, p) in result["points"].as_array().unwrap().iter().enumerate() {
            let position: [f64; 3] = serde_json::from_value(p["position"].clone()).unwrap();
            let error = (Vector3::from(position) - Vector3::from(point(i))).norm();
            assert!(
                error < 1e-9,
                "{} point {i}: off by {error}",
                result["method"]
            );
            for e in p["reprojection_errors_px"].as_array().unwrap() {
                assert!(e.as_f64().unwrap() < 1e-7, "{e} px in the distorted image");
            }
        }
    }
}

async fn triangulate_reports_undistortion_failures_per_point(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(3, &["midpoint"]);
    // The first camera becomes SIMPLE_RADIAL with k = -0.12 (a fold at normalised radius
    // 1.67, image radius 1.11): 700 px from the centre at f = 300 px has no ray.
    body["cameras"][0] = json!({"model": "SIMPLE_RADIAL", "params": [300.0, 320.0, 240.0, -0.12],
        "width": 640, "height": 480, "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "center": [0.0, 0.0, -5.0]});
    body["points"][1]["observations"][0]["pixel"] = json!([1020.0, 240.0]);
    let response = app.post_triangulate(&body).await;
    assert_eq!(response.status(), 200);
    let body: Value = response.json().await.unwrap();
    let result = &body["results"][0];
    assert_eq!(result["points"][1]["status"], "undistortion_failed");
    assert_eq!(result["points"][1]["position"], Value::Null);
    assert_eq!(result["summary"]["undistortion_failed"], 1);
}

async fn triangulate_points_lens_and_rotation_errors_at_their_field(store: Store) {
    let app = TestApp::spawn(store).await;
    let cases: [(&str, Value, &str, &str); 5] = [
        (
            "/model",
            json!("KANNALA_BRANDT"),
            "/cameras/0/model",
            "unknown camera model KANNALA_BRANDT (supported: SIMPLE_PINHOLE, ",
        ),
        (
            "/params",
            json!([300.0, 300.0, 320.0, 240.0, 0.1]),
            "/cameras/0/params",
            "OPENCV takes 8 params (fx, fy, cx, cy, k1, k2, p1, p2), got 5",
        ),
        (
            "/quaternion",
            json!([1.0, 0.0, 0.01, 0.0]),
            "/cameras/0/quaternion",
            "quaternion [w, x, y, z] has norm",
        ),
        (
            "/rotation",
            json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            "/cameras/0/quaternion",
            "give exactly one of rotation, quaternion or rotation_vector",
        ),
        (
            "/intrinsics",
            json!({"fx": 1.0, "fy": 1.0, "cx": 0.0, "cy": 0.0}),
            "/cameras/0/model",
            "give either intrinsics or a model, not both",
        ),
    ];
    for (field, value, pointer, start) in cases {
        let mut body = request(2, &["midpoint"]);
        body["cameras"][0][&field[1..]] = value;
        let problem = problem(app.post_triangulate(&body).await, 422).await;
        assert_eq!(problem["pointer"], pointer, "{field}: {problem}");
        let detail = problem["detail"].as_str().unwrap();
        assert!(detail.starts_with(start), "{field}: {detail}");
    }
}
