//! The uncertainty fields of `POST /v1/triangulate` and `POST /v1/triangulations`:
//! results equal the library's for the same inputs (oracle: `triangulate_point` on views
//! built directly), every validation error has its pointer, the defaults reduce to the
//! documented methods, and covariances appear only when asked.

use nalgebra::{Matrix2, Matrix3, Matrix6, Vector2, Vector3};
use serde_json::{Value, json};
use trilab::geometry::rotation::exp;
use trilab::geometry::{Camera, Intrinsics, Pose};
use trilab::triangulation::{Method, PointResult, TriangulationOptions, View, triangulate_point};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::two_view_request;

crate::on_each_store!(
    results_and_covariances_equal_the_library_for_every_method_and_endpoint,
    without_uncertainties_the_method_is_first_order_l2_and_with_centre_noise_the_midpoint,
    covariances_appear_only_when_asked_and_are_null_without_a_position,
    invalid_uncertainties_are_422_with_the_pointer_on_both_endpoints,
    the_methods_list_says_what_the_uncertainty_method_reads,
    reconstruction_tracks_refuse_pixel_uncertainties_they_would_ignore,
);

/// Three cameras around the origin, as (centre, twist about the camera's own axes of a
/// camera looking at the origin).
const RIG: [([f64; 3], [f64; 3]); 3] = [
    ([-6.0, 0.5, -5.0], [0.02, -0.03, 0.4]),
    ([5.0, -0.5, -6.0], [-0.04, 0.01, -0.7]),
    ([0.5, 3.0, -7.0], [0.0, 0.05, 1.2]),
];
const K: Intrinsics = Intrinsics {
    fx: 320.0,
    fy: 300.0,
    cx: 320.0,
    cy: 240.0,
    skew: 0.0,
};
const POINTS: usize = 6;

fn cameras() -> Vec<Camera> {
    RIG.iter()
        .map(|(c, twist)| {
            let centre = Vector3::from(*c);
            let z = -centre.normalize();
            let x = Vector3::y().cross(&z).normalize();
            let looking =
                Matrix3::from_rows(&[x.transpose(), z.cross(&x).transpose(), z.transpose()]);
            let rotation = exp(&Vector3::from(*twist)) * looking;
            Camera::new(K, Pose::from_center(rotation, centre)).unwrap()
        })
        .collect()
}

fn camera_json(camera: &Camera) -> Value {
    let r = camera.cam_from_world().rotation;
    let c = camera.center();
    json!({
        "intrinsics": {"fx": K.fx, "fy": K.fy, "cx": K.cx, "cy": K.cy},
        "rotation": (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
        "center": [c.x, c.y, c.z],
    })
}

fn rows<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| (0..N).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A full, correlated pose covariance (rotation block ~ (0.3 deg)^2, centre ~ (0.05)^2).
fn pose_covariance() -> Matrix6<f64> {
    let root = Matrix6::from_fn(|i, j| {
        let scale = if i < 3 { 0.005 } else { 0.05 };
        scale
            * (if i == j {
                1.0
            } else {
                0.2 * ((i + 2 * j) % 3) as f64 - 0.2
            })
    });
    root * root.transpose()
}

fn pixel_covariance() -> Matrix2<f64> {
    Matrix2::new(0.8, 0.3, 0.3, 0.5)
}

/// The point `i` of the scene and its pixel in `camera`, with a deterministic ~1 px offset.
fn observation(camera: &Camera, i: usize, c: usize) -> Vector2<f64> {
    let offset = Vector2::new(
        ((i * 3 + c) % 5) as f64 * 0.4 - 0.8,
        ((i + 2 * c) % 3) as f64 - 1.0,
    );
    camera.project(&true_point(i)).unwrap() + offset
}

fn true_point(i: usize) -> Vector3<f64> {
    let t = i as f64;
    Vector3::new(
        (t * 0.7) % 2.0 - 1.0,
        (t * 0.4) % 1.5 - 0.7,
        (t * 0.3) % 2.0,
    )
}

/// Camera 0 with a full pose covariance, camera 1 with isotropic sigmas, camera 2 exact;
/// observations with a pixel sigma, a pixel covariance or nothing, in turn.
fn request(methods: &[&str], options: Value) -> Value {
    let cameras = cameras();
    let mut camera_values: Vec<Value> = cameras.iter().map(camera_json).collect();
    camera_values[0]["pose_covariance"] = json!(rows(&pose_covariance()));
    camera_values[1]["position_sigma"] = json!(0.04);
    camera_values[1]["rotation_sigma_deg"] = json!(0.2);
    let points: Vec<Value> = (0..POINTS)
        .map(|i| {
            let observations: Vec<Value> = (0..3)
                .map(|c| {
                    let pixel = observation(&cameras[c], i, c);
                    let mut o = json!({"camera": c, "pixel": [pixel.x, pixel.y]});
                    match (i + c) % 3 {
                        0 => o["pixel_sigma"] = json!(0.7),
                        1 => o["pixel_covariance"] = json!(rows(&pixel_covariance())),
                        _ => {}
                    }
                    o
                })
                .collect();
            json!({"observations": observations})
        })
        .collect();
    let body =
        json!({"cameras": camera_values, "points": points, "methods": methods, "options": options});
    // As the server reads it (serde_json's parser is not exactly round-trip).
    serde_json::from_str(&body.to_string()).unwrap()
}

fn array<const N: usize>(value: &Value) -> nalgebra::SVector<f64, N> {
    nalgebra::SVector::from_fn(|i, _| value[i].as_f64().unwrap())
}

fn square<const N: usize>(value: &Value) -> nalgebra::SMatrix<f64, N, N> {
    nalgebra::SMatrix::from_fn(|i, j| value[i][j].as_f64().unwrap())
}

/// The library's results for the inputs of `body` (a [`request`]), views built directly.
fn library(body: &Value, method: Method, options: &TriangulationOptions) -> Vec<PointResult> {
    let cameras: Vec<Camera> = body["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let pose = Pose::from_center(square::<3>(&c["rotation"]), array::<3>(&c["center"]));
            Camera::new(K, pose).unwrap()
        })
        .collect();
    let sigma = |v: &Value| v.as_f64().unwrap();
    (0..POINTS)
        .map(|i| {
            let observations = body["points"][i]["observations"].as_array().unwrap();
            let views: Vec<View<'_>> = (0..3)
                .map(|c| {
                    let (camera, o) = (&body["cameras"][c], &observations[c]);
                    let mut view = View::new(&cameras[c], array::<2>(&o["pixel"]));
                    view = match c {
                        0 => view.with_pose_covariance(square::<6>(&camera["pose_covariance"])),
                        1 => view.with_pose_sigmas(
                            sigma(&camera["position_sigma"]),
                            sigma(&camera["rotation_sigma_deg"]).to_radians(),
                        ),
                        _ => view,
                    };
                    match (i + c) % 3 {
                        0 => view.with_pixel_sigma(sigma(&o["pixel_sigma"])),
                        1 => view.with_pixel_covariance(square::<2>(&o["pixel_covariance"])),
                        _ => view,
                    }
                })
                .collect();
            triangulate_point(method, &views, options).unwrap()
        })
        .collect()
}

fn vector(value: &Value) -> Vector3<f64> {
    let v: [f64; 3] = serde_json::from_value(value.clone()).unwrap();
    Vector3::from(v)
}

fn matrix(value: &Value) -> Matrix3<f64> {
    let m: [[f64; 3]; 3] = serde_json::from_value(value.clone()).unwrap();
    Matrix3::from_fn(|i, j| m[i][j])
}

async fn results_and_covariances_equal_the_library_for_every_method_and_endpoint(store: Store) {
    let app = TestApp::spawn(store).await;
    let methods = ["uncertainty", "midpoint", "l2", "dlt"];
    let body = request(&methods, json!({"covariance": true}));
    let response = app.post_triangulate(&body).await;
    assert_eq!(response.status(), 200);
    let direct: Value = response.json().await.unwrap();
    let options = TriangulationOptions {
        covariance: true,
        ..TriangulationOptions::default()
    };
    for (m, id) in methods.iter().enumerate() {
        let expected = library(&body, id.parse().unwrap(), &options);
        let points = direct["results"][m]["points"].as_array().unwrap();
        for (i, (got, want)) in points.iter().zip(&expected).enumerate() {
            let position = want.position.unwrap();
            assert!(
                (vector(&got["position"]) - position).norm() < 1e-12,
                "{id} point {i}: {} vs {position}",
                vector(&got["position"])
            );
            let covariance = want.covariance.unwrap();
            assert!(
                (matrix(&got["covariance"]) - covariance).norm() < 1e-12 * covariance.norm(),
                "{id} point {i}"
            );
        }
    }
    // The estimate depends on the uncertainties: without them it is another point.
    let plain = library(&body, Method::Uncertainty, &options);
    let stripped = TriangulationOptions::default();
    let cameras = cameras();
    let views: Vec<View<'_>> = (0..3)
        .map(|c| View::new(&cameras[c], observation(&cameras[c], 0, c)))
        .collect();
    let without = triangulate_point(Method::Uncertainty, &views, &stripped).unwrap();
    assert!((plain[0].position.unwrap() - without.position.unwrap()).norm() > 1e-4);

    // The batch endpoint takes the same fields and stores the same document.
    let submitted = app.post_triangulations(&body).await;
    assert_eq!(submitted.status(), 202);
    let job: Value = submitted.json().await.unwrap();
    let id = job["id"].as_str().unwrap();
    let finished = app.wait_until_finished(id).await;
    assert_eq!(finished["status"], "succeeded", "{finished}");
    let stored: Value = app.get_job_result(id).await.json().await.unwrap();
    assert_eq!(stored, direct);
}

async fn without_uncertainties_the_method_is_first_order_l2_and_with_centre_noise_the_midpoint(
    store: Store,
) {
    let app = TestApp::spawn(store).await;
    let mut body = request(&["uncertainty", "l2", "midpoint"], json!({}));
    for camera in body["cameras"].as_array_mut().unwrap() {
        let camera = camera.as_object_mut().unwrap();
        for field in ["pose_covariance", "position_sigma", "rotation_sigma_deg"] {
            camera.remove(field);
        }
    }
    for point in body["points"].as_array_mut().unwrap() {
        for o in point["observations"].as_array_mut().unwrap() {
            let o = o.as_object_mut().unwrap();
            o.remove("pixel_sigma");
            o.remove("pixel_covariance");
        }
    }
    let result: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let positions = |m: usize| -> Vec<Vector3<f64>> {
        result["results"][m]["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| vector(&p["position"]))
            .collect()
    };
    let (unc, l2) = (positions(0), positions(1));
    // First-order L2: the distance to the L2 point is a small fraction of L2's own error.
    let apart: f64 = unc.iter().zip(&l2).map(|(a, b)| (a - b).norm()).sum();
    let error: f64 = l2
        .iter()
        .enumerate()
        .map(|(i, p)| (p - true_point(i)).norm())
        .sum();
    assert!(apart < 0.05 * error, "{apart} vs {error}");
    // The same as the library with plain views (its documented default, 1 px, exact pose).
    let cameras = cameras();
    for (i, got) in unc.iter().enumerate() {
        let views: Vec<View<'_>> = (0..3)
            .map(|c| View::new(&cameras[c], observation(&cameras[c], i, c)))
            .collect();
        let want = triangulate_point(
            Method::Uncertainty,
            &views,
            &TriangulationOptions::default(),
        )
        .unwrap();
        assert!((got - want.position.unwrap()).norm() < 1e-9);
    }

    // Pure isotropic centre noise (pixels exact): the mid-point.
    for camera in body["cameras"].as_array_mut().unwrap() {
        camera["position_sigma"] = json!(0.1);
    }
    for point in body["points"].as_array_mut().unwrap() {
        for o in point["observations"].as_array_mut().unwrap() {
            o["pixel_sigma"] = json!(0.0);
        }
    }
    let result: Value = app.post_triangulate(&body).await.json().await.unwrap();
    for (a, b) in result["results"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .zip(result["results"][2]["points"].as_array().unwrap())
    {
        let (a, b) = (vector(&a["position"]), vector(&b["position"]));
        assert!((a - b).norm() < 1e-9 * (1.0 + b.norm()), "{a} vs {b}");
    }
}

async fn covariances_appear_only_when_asked_and_are_null_without_a_position(store: Store) {
    let app = TestApp::spawn(store).await;
    for options in [json!({}), json!({"covariance": false})] {
        let body = request(&["uncertainty", "midpoint"], options);
        let result: Value = app.post_triangulate(&body).await.json().await.unwrap();
        for method in result["results"].as_array().unwrap() {
            for p in method["points"].as_array().unwrap() {
                assert!(p.get("covariance").is_none(), "{p}");
            }
        }
    }
    // Parallel rays: no position, the covariance is there but null; for every method.
    let mut body = two_view_request(2);
    body["points"][1]["observations"][0]["pixel"] = json!([320.0, 240.0]);
    body["points"][1]["observations"][1]["pixel"] = json!([320.0, 240.0]);
    body["methods"] = json!(["midpoint", "l2", "uncertainty"]);
    body["options"] = json!({"covariance": true});
    let result: Value = app.post_triangulate(&body).await.json().await.unwrap();
    for method in result["results"].as_array().unwrap() {
        let points = method["points"].as_array().unwrap();
        let covariance = matrix(&points[0]["covariance"]);
        assert!((covariance - covariance.transpose()).norm() <= 1e-12 * covariance.norm());
        assert!(covariance.symmetric_eigenvalues().min() > 0.0, "{method}");
        assert_eq!(points[1]["position"], Value::Null);
        assert_eq!(points[1]["covariance"], Value::Null, "{method}");
    }
}

async fn invalid_uncertainties_are_422_with_the_pointer_on_both_endpoints(store: Store) {
    let app = TestApp::spawn(store).await;
    type Edit = Box<dyn Fn(&mut Value)>;
    let mut asymmetric = rows(&pose_covariance());
    asymmetric[0][4] += 1e-3;
    let mut indefinite = rows(&pose_covariance());
    indefinite[5][5] = -0.01;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            Box::new(move |b| b["cameras"][0]["pose_covariance"] = json!(asymmetric)),
            "/cameras/0/pose_covariance",
            "pose_covariance is not symmetric",
        ),
        (
            Box::new(move |b| b["cameras"][0]["pose_covariance"] = json!(indefinite)),
            "/cameras/0/pose_covariance",
            "pose_covariance is not positive semi-definite",
        ),
        (
            Box::new(|b| b["cameras"][0]["position_sigma"] = json!(0.1)),
            "/cameras/0/pose_covariance",
            "give either pose_covariance or position_sigma / rotation_sigma_deg, not both",
        ),
        (
            Box::new(|b| b["cameras"][1]["position_sigma"] = json!(-0.5)),
            "/cameras/1/position_sigma",
            "must be a finite number >= 0, got -0.5",
        ),
        (
            Box::new(|b| b["cameras"][1]["rotation_sigma_deg"] = json!(-1.0)),
            "/cameras/1/rotation_sigma_deg",
            "must be a finite number >= 0, got -1",
        ),
        (
            Box::new(|b| b["cameras"][0]["pose_covariance"] = json!(vec![vec![0.0; 6]; 5])),
            "/cameras/0/pose_covariance",
            "invalid length 5, expected an array of length 6",
        ),
        (
            Box::new(|b| b["points"][0]["observations"][0]["pixel_sigma"] = json!(-2.0)),
            "/points/0/observations/0/pixel_sigma",
            "must be a finite number >= 0, got -2",
        ),
        (
            Box::new(|b| {
                b["points"][0]["observations"][0]["pixel_covariance"] =
                    json!([[1.0, 0.0], [0.0, 1.0]])
            }),
            "/points/0/observations/0/pixel_covariance",
            "give either pixel_sigma or pixel_covariance, not both",
        ),
        (
            Box::new(|b| {
                b["points"][0]["observations"][1]["pixel_covariance"] =
                    json!([[1.0, 0.5], [0.0, 1.0]])
            }),
            "/points/0/observations/1/pixel_covariance",
            "pixel_covariance is not symmetric",
        ),
        (
            Box::new(|b| {
                b["points"][0]["observations"][1]["pixel_covariance"] =
                    json!([[1.0, 2.0], [2.0, 1.0]])
            }),
            "/points/0/observations/1/pixel_covariance",
            "pixel_covariance is not positive semi-definite",
        ),
        (
            // Camera 2 is exact: a zero pixel sigma there leaves the ray without uncertainty.
            Box::new(|b| b["points"][3]["observations"][2]["pixel_sigma"] = json!(0.0)),
            "/points/3/observations/2",
            "the uncertainty method needs every ray uncertain",
        ),
    ];
    for (edit, pointer, reason) in cases {
        let mut body = request(&["uncertainty", "midpoint"], json!({"covariance": true}));
        edit(&mut body);
        for response in [
            app.post_triangulate(&body).await,
            app.post_triangulations(&body).await,
        ] {
            let problem = problem(response, 422).await;
            assert_eq!(problem["pointer"], pointer, "{problem}");
            assert!(
                problem["detail"].as_str().unwrap().starts_with(reason),
                "{problem}"
            );
        }
    }
    // A non-finite sigma cannot be written in JSON: a number beyond f64 is malformed (400).
    let mut body = request(&["uncertainty"], json!({}));
    body["points"][1]["observations"][1]["pixel_sigma"] = json!(12345.5);
    let text = serde_json::to_string(&body)
        .unwrap()
        .replace("12345.5", "1e999");
    for path in ["/v1/triangulate", "/v1/triangulations"] {
        let response = app
            .post_raw(path, Some("application/json"), text.clone().into_bytes())
            .await;
        let problem = problem(response, 400).await;
        assert_eq!(problem["type"], "/problems/malformed-json");
        assert!(
            problem["detail"]
                .as_str()
                .unwrap()
                .contains("number out of range"),
            "{problem}"
        );
    }
    // A zero pixel sigma on an exact camera is fine for methods that do not weight rays.
    let mut body = request(&["midpoint"], json!({"covariance": true}));
    body["points"][3]["observations"][2]["pixel_sigma"] = json!(0.0);
    assert_eq!(app.post_triangulate(&body).await.status(), 200);
}

async fn the_methods_list_says_what_the_uncertainty_method_reads(store: Store) {
    let app = TestApp::spawn(store).await;
    let methods: Vec<Value> = app.get_methods().await.json().await.unwrap();
    for method in &methods {
        let inputs = method["uncertainty_inputs"].as_array().unwrap();
        if method["id"] == "uncertainty" {
            let text = serde_json::to_string(inputs).unwrap();
            for field in [
                "pose_covariance",
                "position_sigma",
                "rotation_sigma_deg",
                "pixel_sigma",
                "pixel_covariance",
            ] {
                assert!(text.contains(field), "{field} missing from {text}");
            }
        } else {
            assert!(inputs.is_empty(), "{method}");
        }
    }
}

async fn reconstruction_tracks_refuse_pixel_uncertainties_they_would_ignore(store: Store) {
    let app = TestApp::spawn(store).await;
    let intrinsics = json!({"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0});
    let tracks: Vec<Value> = (0..8)
        .map(|i| {
            let pixel = [300.0 + i as f64, 200.0 + 3.0 * i as f64];
            json!({"observations": [{"camera": 0, "pixel": pixel}, {"camera": 1, "pixel": pixel}]})
        })
        .collect();
    let mut body = json!({"cameras": [{"intrinsics": intrinsics}, {"intrinsics": intrinsics}],
                          "tracks": tracks});
    body["tracks"][5]["observations"][1]["pixel_covariance"] = json!([[1.0, 0.0], [0.0, 1.0]]);
    let problem = problem(app.post_reconstructions(&body).await, 422).await;
    assert_eq!(
        problem["pointer"], "/tracks/5/observations/1/pixel_covariance",
        "{problem}"
    );
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .starts_with("not used here")
    );
}
