//! Output formats of `POST /v1/triangulate` and `GET /v1/jobs/{id}/result`: CSV, PLY and
//! COLMAP downloads hold exactly what the JSON result holds, `method=` picks one method,
//! bad queries are problems naming their parameter.

use std::io::Read;

use reqwest::Method;
use serde_json::{Value, json};
use trilab::io::colmap::{ColmapTextFiles, read_text};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::{camera, two_view_request};

crate::on_each_store!(
    csv_parses_back_to_the_json_numbers_exactly,
    binary_ply_decodes_to_the_positions,
    ply_excludes_a_point_that_is_not_ok_and_counts_it,
    colmap_zip_reads_back_to_the_cameras_poses_points_and_ids,
    method_is_required_with_two_methods,
    an_unknown_format_is_a_problem_naming_format,
    a_job_result_downloads_in_every_format,
);

async fn post(app: &TestApp, query: &str, body: &Value) -> reqwest::Response {
    app.request(
        Method::POST,
        &format!("/v1/triangulate?{query}"),
        Some(body),
    )
    .await
}

/// Asserts the content type and disposition of a download and returns its bytes.
async fn download(response: reqwest::Response, content_type: &str, filename: &str) -> Vec<u8> {
    assert_eq!(response.status(), 200, "{}", response.url());
    let header = |name: &str| {
        response
            .headers()
            .get(name)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_owned()
    };
    assert_eq!(header("content-type"), content_type);
    assert_eq!(
        header("content-disposition"),
        format!("attachment; filename=\"{filename}\"")
    );
    response.bytes().await.unwrap().to_vec()
}

async fn json_result(app: &TestApp, body: &Value) -> Value {
    app.post_triangulate(body).await.json().await.unwrap()
}

fn number(field: &str) -> Option<f64> {
    (!field.is_empty()).then(|| field.parse().unwrap())
}

fn mean(errors: &Value) -> Option<f64> {
    let errors: Vec<f64> = errors
        .as_array()?
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
}

async fn csv_parses_back_to_the_json_numbers_exactly(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = two_view_request(12);
    let expected = json_result(&app, &body).await;
    let bytes = download(
        post(&app, "format=csv", &body).await,
        "text/csv; charset=utf-8",
        "triangulation-midpoint.csv",
    )
    .await;
    let text = String::from_utf8(bytes).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(trilab::io::CSV_HEADER));
    let points = expected["results"][0]["points"].as_array().unwrap();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), points.len());
    for (row, p) in rows.iter().zip(points) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(
            (f[0], f[1], f[5]),
            (p["id"].as_str().unwrap(), "midpoint", "ok")
        );
        for k in 0..3 {
            assert_eq!(number(f[2 + k]), p["position"][k].as_f64(), "{row}");
        }
        assert_eq!(number(f[6]), p["parallax_deg"].as_f64());
        assert_eq!(number(f[7]), mean(&p["reprojection_errors_px"]));
    }
}

/// The header, and the `(x, y, z, error)` doubles after it.
fn decode_ply(bytes: &[u8]) -> (String, Vec<[f64; 4]>) {
    let end = b"end_header\n";
    let at = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header = String::from_utf8(bytes[..at].to_vec()).unwrap();
    let vertices = bytes[at..]
        .chunks_exact(32)
        .map(|v| {
            std::array::from_fn(|k| f64::from_le_bytes(v[8 * k..8 * k + 8].try_into().unwrap()))
        })
        .collect();
    (header, vertices)
}

async fn binary_ply_decodes_to_the_positions(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = two_view_request(5);
    let expected = json_result(&app, &body).await;
    let bytes = download(
        post(&app, "format=ply", &body).await,
        "application/x-ply",
        "triangulation-midpoint.ply",
    )
    .await;
    let (header, vertices) = decode_ply(&bytes);
    assert!(
        header.starts_with("ply\nformat binary_little_endian 1.0\n"),
        "{header}"
    );
    assert!(header.contains("element vertex 5\n"), "{header}");
    assert!(
        header.contains("comment trilab: 0 points excluded"),
        "{header}"
    );
    assert_eq!(vertices.len(), 5);
    for (v, p) in vertices
        .iter()
        .zip(expected["results"][0]["points"].as_array().unwrap())
    {
        for k in 0..3 {
            assert_eq!(Some(v[k]), p["position"][k].as_f64());
        }
        assert_eq!(Some(v[3]), mean(&p["reprojection_errors_px"]));
    }
}

async fn ply_excludes_a_point_that_is_not_ok_and_counts_it(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(3);
    // Parallel rays: low parallax, no position.
    body["points"][1]["observations"] = json!([
        {"camera": 0, "pixel": [320.0, 240.0]}, {"camera": 1, "pixel": [320.0, 240.0]}]);
    let bytes = download(
        post(&app, "format=ply-ascii", &body).await,
        "application/x-ply",
        "triangulation-midpoint.ply",
    )
    .await;
    let text = String::from_utf8(bytes).unwrap();
    assert!(text.contains("comment trilab: 1 points excluded"), "{text}");
    assert!(text.contains("element vertex 2\n"), "{text}");
    let after = text.split("end_header\n").nth(1).unwrap();
    assert_eq!(after.lines().count(), 2);
}

/// A camera's model name, params and image size.
type Lens<'a> = (&'a str, Vec<f64>, Option<(u64, u64)>);

fn unzip(bytes: &[u8]) -> ColmapTextFiles {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut file = |name: &str| {
        let mut text = String::new();
        archive
            .by_name(name)
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        text
    };
    ColmapTextFiles {
        cameras: file("cameras.txt"),
        images: file("images.txt"),
        points3d: file("points3D.txt"),
    }
}

async fn colmap_zip_reads_back_to_the_cameras_poses_points_and_ids(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(4);
    for (i, p) in body["points"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        p["id"] = json!((100 + i).to_string());
    }
    body["cameras"][1] = json!({"intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
        "distortion": [0.0, 0.0, 0.0, 0.0, 0.0], "quaternion": [1.0, 0.0, 0.0, 0.0],
        "center": [1.0, 0.0, -5.0]});
    for p in body["points"].as_array_mut().unwrap() {
        p["observations"][1]["camera"] = json!(1);
    }
    let expected = json_result(&app, &body).await;
    let bytes = download(
        post(&app, "format=colmap", &body).await,
        "application/zip",
        "triangulation-midpoint.zip",
    )
    .await;
    let model = read_text(&unzip(&bytes)).unwrap();
    let models: Vec<Lens> = model
        .cameras
        .iter()
        .map(|c| {
            (
                c.model().id().name(),
                c.model().params().to_vec(),
                c.model().image_size(),
            )
        })
        .collect();
    assert_eq!(
        models[0],
        (
            "PINHOLE",
            vec![300.0, 300.0, 320.0, 240.0],
            Some((640, 480))
        )
    );
    assert_eq!(models[1].0, "FULL_OPENCV");
    assert_eq!(models[1].1.len(), 12);
    let names: Vec<&str> = model.images.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["cam0", "camera_1"]);
    assert_eq!(model.images[0].quaternion_wxyz, [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(model.images[0].translation, [0.0, 0.0, 5.0]);
    assert_eq!(model.images[1].translation, [-1.0, 0.0, 5.0]);
    let points = expected["results"][0]["points"].as_array().unwrap();
    assert_eq!(model.points.len(), points.len());
    for (k, (written, p)) in model.points.iter().zip(points).enumerate() {
        assert_eq!(written.point3d_id, 100 + k as u64);
        for i in 0..3 {
            assert_eq!(Some(written.xyz[i]), p["position"][i].as_f64());
        }
        assert_eq!(written.track.len(), 2);
        let keypoint = model.images[1].points2d[written.track[1].point2d_idx as usize];
        assert_eq!(keypoint.point3d_id, Some(written.point3d_id));
        let pixel = &body["points"][k]["observations"][1]["pixel"];
        assert_eq!(Some(keypoint.xy[0]), pixel[0].as_f64());
    }
    // Skew has no COLMAP form.
    body["cameras"][0]["intrinsics"]["skew"] = json!(0.5);
    let skewed = problem(post(&app, "format=colmap", &body).await, 422).await;
    assert_eq!(skewed["pointer"], "/cameras/0/intrinsics/skew");
}

async fn method_is_required_with_two_methods(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(3);
    body["methods"] = json!(["midpoint", "l2"]);
    let missing = problem(post(&app, "format=csv", &body).await, 422).await;
    assert_eq!(
        missing["detail"],
        "give method=ID for format csv: one of midpoint, l2"
    );
    let unknown = problem(post(&app, "format=csv&method=dlt", &body).await, 422).await;
    assert!(
        unknown["detail"]
            .as_str()
            .unwrap()
            .ends_with("one of midpoint, l2"),
        "{unknown}"
    );
    let bytes = download(
        post(&app, "format=csv&method=l2", &body).await,
        "text/csv; charset=utf-8",
        "triangulation-l2.csv",
    )
    .await;
    assert!(
        String::from_utf8(bytes)
            .unwrap()
            .lines()
            .skip(1)
            .all(|l| l.contains(",l2,"))
    );
}

async fn an_unknown_format_is_a_problem_naming_format(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = json!({"cameras": [camera(0), camera(1)], "points": []});
    let bad = problem(post(&app, "format=xyz", &body).await, 400).await;
    assert_eq!(bad["type"], "/problems/invalid-query");
    let detail = bad["detail"].as_str().unwrap();
    assert!(detail.contains("format: unknown format 'xyz'"), "{detail}");
    assert!(
        detail.contains("json, csv, ply, ply-ascii, colmap, arrow"),
        "{detail}"
    );
}

async fn a_job_result_downloads_in_every_format(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = two_view_request(6);
    body["methods"] = json!(["midpoint", "l2"]);
    let job: Value = app.post_triangulations(&body).await.json().await.unwrap();
    let id = job["id"].as_str().unwrap().to_owned();
    app.wait_until_finished(&id).await;
    let expected: Value = app.get_job_result(&id).await.json().await.unwrap();
    let get = |query: String| {
        let app = &app;
        let path = format!("/v1/jobs/{}/result?{query}", id);
        async move { app.request(Method::GET, &path, None).await }
    };
    let csv = download(
        get("format=csv&method=l2".into()).await,
        "text/csv; charset=utf-8",
        &format!("triangulation-{id}-l2.csv"),
    )
    .await;
    let rows: Vec<String> = String::from_utf8(csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(str::to_owned)
        .collect();
    let l2 = &expected["results"][1]["points"];
    for (k, row) in rows.iter().enumerate() {
        let x = row.split(',').nth(2).unwrap();
        assert_eq!(number(x), l2[k]["position"][0].as_f64());
    }
    let ply = download(
        get("format=ply&method=midpoint".into()).await,
        "application/x-ply",
        &format!("triangulation-{id}-midpoint.ply"),
    )
    .await;
    assert_eq!(decode_ply(&ply).1.len(), 6);
    let zip = download(
        get("format=colmap&method=l2".into()).await,
        "application/zip",
        &format!("triangulation-{id}-l2.zip"),
    )
    .await;
    assert_eq!(read_text(&unzip(&zip)).unwrap().points.len(), 6);
    let missing = problem(get("format=csv".into()).await, 422).await;
    assert!(missing["detail"].as_str().unwrap().contains("midpoint, l2"));
    problem(get("format=pdf".into()).await, 400).await;
}
