//! `POST /v1/reconstructions`: poses and points recovered from synthetic tracks, evaluated
//! against the scene's ground truth, and every rejection with its status and pointer.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use trilab::geometry::{Camera, CameraModel, LensCamera};
use trilab::triangulation::{Observation, Track};

use crate::common::app::{Store, TestApp, problem};
use crate::common::sfm_scenes::{Scene, scene};

crate::on_each_store!(
    a_noise_free_scene_is_recovered_exactly,
    pixel_noise_gives_small_errors_and_the_same_seed_the_same_result,
    the_event_stream_counts_the_pipeline_steps,
    all_points_estimation_uses_every_point_and_without_ground_truth_evaluates_nothing,
    the_default_method_is_midpoint_and_points_alone_may_be_the_truth,
    invalid_requests_are_422_with_the_field_pointer,
    limits_size_and_content_type_are_enforced,
    a_scene_seen_through_lenses_is_recovered_as_through_their_pinhole_cameras,
    lens_errors_and_unusable_observations_are_422_at_their_field,
);

/// The request body of a scene: camera `i` named `c{i}`, track `t` named `t{t}`, observed
/// by camera id; the ground truth of the scene's points and poses.
pub(crate) fn body(scene: &Scene, methods: &[&str], options: Value) -> Value {
    let cameras: Vec<Value> = scene
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let k = c.intrinsics();
            json!({"id": format!("c{i}"),
                   "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}})
        })
        .collect();
    let tracks: Vec<Value> = scene
        .tracks
        .iter()
        .enumerate()
        .map(|(t, track)| {
            let observations: Vec<Value> = track
                .observations
                .iter()
                .map(|o| json!({"camera": format!("c{}", o.camera), "pixel": [o.pixel.x, o.pixel.y]}))
                .collect();
            json!({"id": format!("t{t}"), "observations": observations})
        })
        .collect();
    let points: Vec<[f64; 3]> = scene.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let poses: Vec<Value> = scene
        .poses()
        .iter()
        .map(|p| {
            let r = p.rotation;
            json!({"rotation": [[r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                                [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                                [r[(2, 0)], r[(2, 1)], r[(2, 2)]]],
                   "translation": [p.translation.x, p.translation.y, p.translation.z]})
        })
        .collect();
    json!({"cameras": cameras, "tracks": tracks, "methods": methods,
           "ground_truth": {"points": points, "cameras": poses}, "options": options})
}

pub(crate) fn seeded_scene(seed: u64, cameras: usize, points: usize, sigma: f64) -> Scene {
    scene(&mut ChaCha8Rng::seed_from_u64(seed), cameras, points, sigma)
}

/// Submits, checks the 202 and its Location, waits, and returns the job and its result.
pub(crate) async fn run(app: &TestApp, body: &Value) -> (Value, Value) {
    let response = app.post_reconstructions(body).await;
    assert_eq!(response.status(), 202);
    let location = response.headers()["location"].to_str().unwrap().to_owned();
    let job: Value = response.json().await.unwrap();
    assert_eq!(job["kind"], "reconstruction");
    let id = job["id"].as_str().unwrap().to_owned();
    assert_eq!(location, format!("/v1/jobs/{id}"));
    let job = app.wait_until_finished(&id).await;
    let result = app.get_job_result(&id).await;
    if job["status"] != "succeeded" {
        return (job, Value::Null);
    }
    assert_eq!(result.status(), 200);
    (job, result.json().await.unwrap())
}

fn max_camera_errors(result: &Value) -> (f64, f64) {
    let errors = result["camera_errors"].as_array().expect("camera errors");
    let max = |field: &str| {
        errors
            .iter()
            .map(|e| e[field].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    (
        max("rotation_error_deg"),
        max("translation_direction_error_deg"),
    )
}

async fn a_noise_free_scene_is_recovered_exactly(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(1, 4, 60, 0.0);
    let (job, result) = run(&app, &body(&scene, &["midpoint", "l2"], json!({}))).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    // 6 camera pairs, the viewing graph, 2 methods triangulated and evaluated.
    assert_eq!(job["progress"]["done"], 11);
    assert_eq!(job["progress"]["total"], 11);
    let id = job["id"].as_str().unwrap();
    let figures: Vec<Value> = app.get_job_figures(id).await.json().await.unwrap();
    let names: Vec<&str> = figures
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["point_errors", "point_error_quantiles"]);
    for name in names {
        let figure = app.get_job_figure(id, name).await;
        assert_eq!(figure.status(), 200);
        assert_eq!(figure.headers()["content-type"], "image/svg+xml");
        let svg = figure.text().await.unwrap();
        // the legend names every method
        assert!(
            svg.starts_with("<svg") && svg.contains(">\nmidpoint\n<") && svg.contains(">\nl2\n<"),
            "{name}: {svg}"
        );
        let png = app.get_job_figure_file(id, &format!("{name}.png")).await;
        assert_eq!(png.status(), 200, "{name}.png");
        assert_eq!(png.headers()["content-type"], "image/png");
        let png = png.bytes().await.unwrap();
        let pixmap = resvg::tiny_skia::Pixmap::decode_png(&png).expect("a decodable png");
        let document = roxmltree::Document::parse(&svg).unwrap();
        let size = |attribute: &str| -> u32 {
            document
                .root_element()
                .attribute(attribute)
                .unwrap()
                .parse()
                .unwrap()
        };
        assert_eq!(
            (pixmap.width(), pixmap.height()),
            (2 * size("width"), 2 * size("height")),
            "{name}.png is twice the svg's size"
        );
    }
    for file in ["nope.png", "point_errors", "point_errors.gif"] {
        let missing = problem(app.get_job_figure_file(id, file).await, 404).await;
        assert!(
            missing["detail"].as_str().unwrap().contains(file),
            "{missing}"
        );
    }
    let links: Vec<Value> = app.get_job_figures(id).await.json().await.unwrap();
    assert_eq!(
        links[0]["png_href"],
        format!("/v1/jobs/{id}/figures/point_errors.png").as_str()
    );

    let cameras = result["cameras"].as_array().unwrap();
    assert_eq!(cameras.len(), 4);
    assert_eq!(cameras[2]["id"], "c2");
    assert_eq!(
        cameras[0]["rotation"],
        json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    );
    assert_eq!(result["pairs"].as_array().unwrap().len(), 6);
    assert!(
        result["pairs"][0]["iterations"].as_u64().unwrap() > 0,
        "ransac by default"
    );
    let (rotation, direction) = max_camera_errors(&result);
    assert!(
        rotation < 1e-6 && direction < 1e-6,
        "{rotation} {direction}"
    );

    let results = result["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    for (method, expected) in results.iter().zip(["midpoint", "l2"]) {
        assert_eq!(method["method"], expected);
        assert_eq!(method["points"].as_array().unwrap().len(), 60);
        assert_eq!(method["points"][7]["id"], "t7");
        assert_eq!(method["summary"]["ok"], 60);
        let evaluation = &method["evaluation"];
        assert_eq!(evaluation["stats"]["count"], 60);
        let max = evaluation["stats"]["max"].as_f64().unwrap();
        assert!(max < 1e-6, "{expected}: aligned point error {max}");
        assert!(method["evaluation_error"].is_null());
        // The alignment maps the estimated points onto the truth (scale 1 = unit baseline).
        let scale = evaluation["alignment"]["scale"].as_f64().unwrap();
        assert!(scale.is_finite() && scale > 0.0);
    }
}

async fn pixel_noise_gives_small_errors_and_the_same_seed_the_same_result(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(2, 2, 150, 0.5);
    let request = body(&scene, &["midpoint", "l2"], json!({"seed": 11}));
    let (job, result) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    // A narrow field of view couples rotation and translation errors; zero without noise
    // (the test above). The least-Sampson-cost pose of this scene, which MSAC's non-linear
    // refinement reaches, is 2.37 degrees in rotation and 1.68 in direction from the truth
    // (measured: refining from the true pose ends at the same minimum, Sampson cost 36.60
    // against 38.16 at the truth); the all-points five-point estimate happens to be closer
    // (0.88 degrees) at a higher cost (37.13).
    let (rotation, direction) = max_camera_errors(&result);
    assert!(
        (1e-3..3.0).contains(&rotation) && (1e-3..3.0).contains(&direction),
        "{rotation} {direction}"
    );
    assert!(result["pairs"][0]["inliers"].as_u64().unwrap() >= 140);
    for method in result["results"].as_array().unwrap() {
        let stats = &method["evaluation"]["stats"];
        let mean = stats["mean"].as_f64().unwrap();
        // Points span a 4-unit cube seen from about 10 units; 0.5 px is about 0.01 units.
        assert!(
            mean > 1e-4 && mean < 0.1,
            "{}: mean error {mean}",
            method["method"]
        );
        assert!(
            method["summary"]["mean_reprojection_error_px"]
                .as_f64()
                .unwrap()
                < 1.5
        );
    }
    let (_, again) = run(&app, &request).await;
    assert_eq!(again, result, "deterministic in the request and seed");
}

async fn the_event_stream_counts_the_pipeline_steps(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(4, 5, 80, 0.5);
    let response = app
        .post_reconstructions(&body(&scene, &["midpoint", "l2", "dlt"], json!({})))
        .await;
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    let events = app.get_job_events(job["id"].as_str().unwrap()).await;
    let (last_name, last) = events.last().unwrap();
    assert_eq!(last_name, "end");
    assert_eq!(last["status"], "succeeded", "{last}");
    // 10 camera pairs, the viewing graph, 3 methods triangulated and evaluated.
    assert_eq!(last["progress"]["done"], 17);
    assert_eq!(last["progress"]["total"], 17);
    let done: Vec<u64> = events
        .iter()
        .map(|(_, e)| e["progress"]["done"].as_u64().unwrap())
        .collect();
    assert!(done.windows(2).all(|w| w[0] <= w[1]), "{done:?}");
    // Every stage a progress event names is one of the reconstruction's, in their order;
    // the end event names none.
    let order = [
        "estimating pairs",
        "averaging the viewing graph",
        "triangulating",
        "evaluating",
    ];
    let stages: Vec<usize> = events
        .iter()
        .filter_map(|(_, e)| e["progress"]["stage"].as_str())
        .map(|stage| order.iter().position(|s| *s == stage).expect(stage))
        .collect();
    assert!(stages.windows(2).all(|w| w[0] <= w[1]), "{stages:?}");
    assert!(last["progress"]["stage"].is_null(), "{last}");
    assert_eq!(last["progress"]["fraction"], 1.0);
}

async fn all_points_estimation_uses_every_point_and_without_ground_truth_evaluates_nothing(
    store: Store,
) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(3, 3, 40, 0.0);
    let mut request = body(
        &scene,
        &[],
        json!({"estimation": "all_points", "solver": "eight_point",
               "rotation_averaging": "robust_l1"}),
    );
    request.as_object_mut().unwrap().remove("ground_truth");
    let (job, result) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    // 3 camera pairs and the viewing graph; no method, no evaluation, no figure.
    assert_eq!(job["progress"]["done"], 4);
    assert_eq!(job["progress"]["total"], 4);
    let figures: Vec<Value> = app
        .get_job_figures(job["id"].as_str().unwrap())
        .await
        .json()
        .await
        .unwrap();
    assert!(figures.is_empty());
    assert!(result["camera_errors"].is_null());
    assert_eq!(result["results"], json!([]));
    assert!(
        result["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["iterations"] == 0 && p["inliers"] == 40)
    );
    let listed: Value = app
        .get_jobs("kind=reconstruction")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(listed["total"], 1);
}

async fn the_default_method_is_midpoint_and_points_alone_may_be_the_truth(store: Store) {
    let app = TestApp::spawn(store).await;
    let scene = seeded_scene(4, 2, 30, 0.0);
    let mut request = body(&scene, &[], json!({}));
    let object = request.as_object_mut().unwrap();
    object.remove("methods");
    object["ground_truth"]
        .as_object_mut()
        .unwrap()
        .remove("cameras");
    let (job, result) = run(&app, &request).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(result["results"][0]["method"], "midpoint");
    assert!(result["camera_errors"].is_null());
    assert!(
        result["results"][0]["evaluation"]["stats"]["max"]
            .as_f64()
            .unwrap()
            < 1e-6
    );
}

/// Sets `value` at `pointer` (which must exist) in a copy of `body`.
pub(crate) fn with(body: &Value, pointer: &str, value: Value) -> Value {
    let mut body = body.clone();
    *body
        .pointer_mut(pointer)
        .unwrap_or_else(|| panic!("{pointer}")) = value;
    body
}

async fn invalid_requests_are_422_with_the_field_pointer(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let scene = seeded_scene(5, 3, 12, 0.0);
    let good = body(&scene, &["midpoint"], json!({}));
    let reflection = json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
    let mut one_camera = good.clone();
    one_camera["cameras"].as_array_mut().unwrap().truncate(1);
    let mut disconnected = good.clone();
    for track in disconnected["tracks"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .skip(3)
    {
        track["observations"].as_array_mut().unwrap().truncate(2);
    }
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            one_camera,
            "/cameras",
            "a reconstruction needs at least 2 cameras, got 1",
        ),
        (
            with(&good, "/cameras/1/intrinsics/fx", json!(-5.0)),
            "/cameras/1/intrinsics",
            "focal lengths must be positive",
        ),
        (
            with(&good, "/cameras/2/id", json!("c0")),
            "/cameras/2/id",
            "duplicate camera id 'c0'",
        ),
        (
            with(&good, "/tracks", json!([])),
            "/tracks",
            "must hold at least one track",
        ),
        (
            with(&good, "/tracks/3/observations/1/camera", json!("nope")),
            "/tracks/3/observations/1/camera",
            "no camera with id 'nope'",
        ),
        (
            with(&good, "/tracks/4/observations/2/camera", json!(7)),
            "/tracks/4/observations/2/camera",
            "camera index 7 out of range (there are 3 cameras)",
        ),
        (
            with(&good, "/tracks/2/observations/1/camera", json!("c0")),
            "/tracks/2/observations/1/camera",
            "camera 0 is already observed by observation 0 of this track",
        ),
        (
            with(
                &good,
                "/tracks/5/observations",
                json!([{"camera": 0, "pixel": [1.0, 2.0]}]),
            ),
            "/tracks/5/observations",
            "a track needs at least 2 observations, got 1",
        ),
        (
            with(&good, "/tracks/0/observations/0/pixel", json!([1.0])),
            "/tracks/0/observations/0/pixel",
            "invalid length 1, expected an array of length 2",
        ),
        (
            with(&good, "/methods", json!(["l7"])),
            "/methods/0",
            "unknown method 'l7'",
        ),
        (
            with(&good, "/methods", json!(["lindstrom"])),
            "/tracks/0/observations",
            "exactly 2 views",
        ),
        (
            disconnected,
            "/tracks",
            "cameras [2] are not linked to camera 0 by pairs sharing at least 5 tracks",
        ),
        (
            with(&good, "/ground_truth/points", json!([[0.0, 0.0, 0.0]])),
            "/ground_truth/points",
            "expected 12 entries (one per track), got 1",
        ),
        (
            with(&good, "/ground_truth/cameras/1/rotation", reflection),
            "/ground_truth/cameras/1/rotation",
            "not a rotation: det = -1.000",
        ),
        (
            with(
                &good,
                "/ground_truth/cameras/0",
                json!({"rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}),
            ),
            "/ground_truth/cameras/0/translation",
            "missing: give exactly one of translation or center",
        ),
        (
            with(&good, "/options", json!({"threshold_px": 0.0})),
            "/options/threshold_px",
            "must be a positive number, got 0",
        ),
        (
            with(
                &good,
                "/options",
                json!({"estimation": "all_points", "ransac": {}}),
            ),
            "/options/ransac",
            "only used with estimation ransac, not all_points",
        ),
        (
            with(&good, "/options", json!({"ransac": {"confidence": 1.5}})),
            "/options/ransac/confidence",
            "must be in (0, 1), got 1.5",
        ),
        (
            with(
                &good,
                "/options",
                json!({"ransac": {"max_iterations": 1000000}}),
            ),
            "/options/ransac/max_iterations",
            "must be between 1 and 100000, got 1000000",
        ),
        (
            with(
                &good,
                "/options",
                json!({"ransac": {"max_iterations": 5, "min_iterations": 6}}),
            ),
            "/options/ransac/min_iterations",
            "must be at most max_iterations (5), got 6",
        ),
        (
            with(
                &good,
                "/options",
                json!({"triangulation": {"tolerance": 2.0}}),
            ),
            "/options/triangulation/tolerance",
            "must be in (0, 1), got 2",
        ),
        (
            with(&good, "/options", json!({"estimation": "lmeds"})),
            "/options/estimation",
            "unknown variant `lmeds`",
        ),
        (
            with(&good, "/options", json!({"seed": -1})),
            "/options/seed",
            "invalid value: integer `-1`",
        ),
    ];
    for (request, pointer, detail) in cases {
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

async fn limits_size_and_content_type_are_enforced(store: Store) {
    let app = TestApp::spawn_with(store, |c| {
        c.workers = 0;
        c.limits.max_reconstruction_cameras = 2;
        c.limits.max_points = 10;
        c.limits.max_body_bytes = 16 * 1024;
    })
    .await;
    let three = body(&seeded_scene(6, 3, 8, 0.0), &["midpoint"], json!({}));
    let limited = problem(app.post_reconstructions(&three).await, 422).await;
    assert_eq!(limited["type"], "/problems/limit-exceeded");
    assert_eq!(limited["pointer"], "/cameras");
    assert_eq!(limited["detail"], "3 cameras exceed the limit of 2");
    let mut many = body(&seeded_scene(6, 2, 11, 0.0), &["midpoint"], json!({}));
    many.as_object_mut().unwrap().remove("ground_truth");
    let limited = problem(app.post_reconstructions(&many).await, 422).await;
    assert_eq!(limited["pointer"], "/tracks");
    assert_eq!(limited["detail"], "11 tracks exceed the limit of 10");
    let large = body(&seeded_scene(6, 2, 200, 0.0), &["midpoint"], json!({}));
    problem(app.post_reconstructions(&large).await, 413).await;
    let text = app
        .post_raw("/v1/reconstructions", Some("text/plain"), b"{}".to_vec())
        .await;
    problem(text, 415).await;
    let malformed = app
        .post_raw(
            "/v1/reconstructions",
            Some("application/json"),
            b"{\"cameras\": [".to_vec(),
        )
        .await;
    problem(malformed, 400).await;
}

/// The lens of camera `i` of a scene: OPENCV (even `i`) or SIMPLE_RADIAL (odd) around the
/// camera's focal length and principal point, as its COLMAP model name and params.
fn scene_lens(camera: &Camera, i: usize) -> (&'static str, Vec<f64>) {
    let k = camera.intrinsics();
    if i.is_multiple_of(2) {
        let params = vec![k.fx, k.fy, k.cx, k.cy, -0.12, 0.03, 0.0004, -0.0003];
        ("OPENCV", params)
    } else {
        ("SIMPLE_RADIAL", vec![k.fx, k.cx, k.cy, -0.05])
    }
}

/// Two requests for the same noise-free scene: one whose cameras carry the lenses of
/// [`scene_lens`] (camera 0 in OpenCV's `intrinsics` + `distortion` form, the others as
/// COLMAP models) with the exact distorted pixels, and one with the lenses' pinhole cameras
/// (the models' `K`, same poses) and the exact undistorted pixels.
fn lens_and_pinhole_requests(seed: u64, cameras: usize, points: usize) -> (Value, Value) {
    let scene = seeded_scene(seed, cameras, points, 0.0);
    let lenses: Vec<(&str, Vec<f64>)> = scene
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| scene_lens(c, i))
        .collect();
    let models: Vec<CameraModel> = lenses
        .iter()
        .map(|(name, params)| CameraModel::from_colmap(name, params, 640, 480).unwrap())
        .collect();
    let pinholes: Vec<Camera> = scene
        .cameras
        .iter()
        .zip(&models)
        .map(|(c, m)| Camera::new(*m.intrinsics(), *c.cam_from_world()).unwrap())
        .collect();
    let exact = |project: &dyn Fn(usize, &nalgebra::Vector3<f64>) -> nalgebra::Vector2<f64>| {
        scene
            .points
            .iter()
            .map(|p| Track {
                observations: (0..cameras)
                    .map(|camera| Observation {
                        camera,
                        pixel: project(camera, p),
                    })
                    .collect(),
            })
            .collect::<Vec<_>>()
    };
    let pinhole_scene = Scene {
        tracks: exact(&|i, p| pinholes[i].project(p).unwrap()),
        cameras: pinholes,
        points: scene.points.clone(),
    };
    let pinhole = body(&pinhole_scene, &["midpoint", "l2"], json!({"seed": 3}));
    let distorted = exact(&|i, p| {
        LensCamera::new(models[i], *scene.cameras[i].cam_from_world())
            .unwrap()
            .project(p)
            .unwrap()
    });
    let mut lens = pinhole.clone();
    for (i, (name, params)) in lenses.iter().enumerate() {
        let camera = &mut lens["cameras"][i];
        if i == 0 {
            camera["distortion"] = json!(params[4..]);
        } else {
            let object = camera.as_object_mut().unwrap();
            object.remove("intrinsics");
            object.insert("model".into(), json!(name));
            object.insert("params".into(), json!(params));
            object.insert("width".into(), json!(640));
            object.insert("height".into(), json!(480));
        }
    }
    for (t, track) in distorted.iter().enumerate() {
        for (j, o) in track.observations.iter().enumerate() {
            lens["tracks"][t]["observations"][j]["pixel"] = json!([o.pixel.x, o.pixel.y]);
        }
    }
    (lens, pinhole)
}

fn vector(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(row) => row.iter().map(|y| y.as_f64().unwrap()).collect(),
            None => vec![x.as_f64().unwrap()],
        })
        .collect()
}

fn max_difference(a: &Value, b: &Value) -> f64 {
    vector(a)
        .iter()
        .zip(vector(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

async fn a_scene_seen_through_lenses_is_recovered_as_through_their_pinhole_cameras(store: Store) {
    let app = TestApp::spawn(store).await;
    let (lens, pinhole) = lens_and_pinhole_requests(7, 4, 50);
    assert_ne!(lens["tracks"], pinhole["tracks"], "the lenses distort");
    let (job, through_lenses) = run(&app, &lens).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let (job, through_pinholes) = run(&app, &pinhole).await;
    assert_eq!(job["status"], "succeeded", "{job}");

    // The same cameras (gauge: camera 0 at [I | 0], unit baseline), with the models' K.
    for (i, (a, b)) in through_lenses["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .zip(through_pinholes["cameras"].as_array().unwrap())
        .enumerate()
    {
        for k in ["fx", "fy", "cx", "cy"] {
            assert_eq!(
                a["intrinsics"][k], pinhole["cameras"][i]["intrinsics"][k],
                "{i}"
            );
        }
        for field in ["rotation", "center"] {
            let d = max_difference(&a[field], &b[field]);
            assert!(d < 1e-9, "camera {i} {field}: {d}");
        }
    }
    let (rotation, direction) = max_camera_errors(&through_lenses);
    assert!(
        rotation < 1e-6 && direction < 1e-6,
        "{rotation} {direction}"
    );
    for (a, b) in through_lenses["results"]
        .as_array()
        .unwrap()
        .iter()
        .zip(through_pinholes["results"].as_array().unwrap())
    {
        let method = &a["method"];
        assert_eq!(a["summary"]["ok"], 50, "{method}");
        let points = |r: &Value| -> Vec<Value> {
            r["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["position"].clone())
                .collect()
        };
        // Points lie within about 1.7 units of the origin, at a scale near 1.
        let d = max_difference(&Value::from(points(a)), &Value::from(points(b)));
        assert!(d < 1e-9, "{method}: points differ by {d}");
        let (ea, eb) = (
            a["evaluation"]["stats"]["max"].as_f64().unwrap(),
            b["evaluation"]["stats"]["max"].as_f64().unwrap(),
        );
        assert!(
            ea < 1e-6 && (ea - eb).abs() < 1e-9,
            "{method}: {ea} vs {eb}"
        );
        // Reprojection errors are those of the undistorted image: zero for exact pixels.
        let reprojection = a["summary"]["mean_reprojection_error_px"].as_f64().unwrap();
        assert!(reprojection < 1e-6, "{method}: {reprojection}");
    }
}

async fn lens_errors_and_unusable_observations_are_422_at_their_field(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let (good, _) = lens_and_pinhole_requests(8, 3, 12);
    let intrinsics = json!({"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0});
    let mut both = good.clone();
    both["cameras"][1]["intrinsics"] = intrinsics;
    let mut neither = good.clone();
    neither["cameras"][0]
        .as_object_mut()
        .unwrap()
        .remove("intrinsics");
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            // Camera 1 is SIMPLE_RADIAL with k = -0.05: distorted radii beyond about 1.72
            // (normalised) are the image of no ray.
            with(
                &good,
                "/tracks/2/observations/1/pixel",
                json!([1.0e5, 1.0e5]),
            ),
            "/tracks/2/observations/1/pixel",
            "cannot be undistorted: pixel lies outside the image of the lens's valid field",
        ),
        (
            both,
            "/cameras/1/model",
            "give either intrinsics or a model, not both",
        ),
        (
            neither,
            "/cameras/0/intrinsics",
            "missing: give intrinsics or a model with params",
        ),
        (
            with(&good, "/cameras/0/distortion", json!([0.1, 0.2, 0.3])),
            "/cameras/0/distortion",
            "distortion takes 4, 5, 8 or 12",
        ),
        (
            with(&good, "/cameras/1/params", json!([500.0, 320.0, 240.0])),
            "/cameras/1/params",
            "SIMPLE_RADIAL takes 4 params",
        ),
        (
            with(&good, "/cameras/2/model", json!("KANNALA")),
            "/cameras/2/model",
            "unknown camera model KANNALA",
        ),
        (
            with(&good, "/cameras/2/height", json!(0)),
            "/cameras/2/height",
            "image width and height must be positive, got 640 x 0",
        ),
    ];
    for (request, pointer, detail) in cases {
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
