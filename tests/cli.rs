//! The `trilab` binary's output commands end quietly when their reader goes away, as
//! `trilab openapi | head` does, instead of panicking on the broken pipe.

use std::io::Read;
use std::process::{Command, Stdio};

/// Runs `trilab args`, reads the first bytes of its output, closes the pipe, and returns
/// the exit status and standard error.
fn read_head_then_close(args: &[&str]) -> (std::process::ExitStatus, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trilab starts");
    let mut head = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout piped")
        .read_exact(&mut head)
        .expect("trilab writes at least 16 bytes");
    // the read end is dropped here: the rest of the output meets a closed pipe
    let output = child.wait_with_output().expect("trilab exits");
    (
        output.status,
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn output_larger_than_a_pipe_buffer_to_a_closed_reader_exits_cleanly() {
    // the OpenAPI document (~145 kB) and a 100-trial sweep's result (~1 MB) exceed the
    // 64 kB pipe buffer, so the write after the reader left fails with EPIPE
    for args in [
        &["openapi"][..],
        &["run", "fig3-position", "--trials", "100", "--quiet"],
    ] {
        let (status, stderr) = read_head_then_close(args);
        assert!(
            status.success(),
            "trilab {args:?}: {status}, stderr: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "trilab {args:?}: {stderr}");
    }
}

/// Runs `trilab args` to completion: exit status, standard output, standard error.
fn run(args: &[&str]) -> (std::process::ExitStatus, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(args)
        .output()
        .expect("trilab runs");
    (
        output.status,
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

const COLMAP_TEXT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/colmap/synthetic/text"
);

/// The answer of `POST /v1/imports/colmap` to the text fixture's three files.
async fn http_import(dir: &str) -> serde_json::Value {
    let temp = tempfile::tempdir().unwrap();
    let mut config = trilab::api::Config::new("127.0.0.1:0".parse().unwrap(), temp.path());
    config.workers = 0;
    let app = trilab::api::App::build(config).await.expect("app builds");
    let url = format!("http://127.0.0.1:{}/v1/imports/colmap", app.port());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async move {
        let _ = stopped.await;
    }));
    let boundary = "trilab-cli-test";
    let mut body = Vec::new();
    for part in ["cameras", "images", "points3D"] {
        let file = format!("{part}.txt");
        body.extend(
            format!(
                "--{boundary}\r\nContent-Disposition: form-data; name=\"{part}\"; \
                 filename=\"{file}\"\r\n\r\n"
            )
            .bytes(),
        );
        body.extend(std::fs::read(format!("{dir}/{file}")).unwrap());
        body.extend(b"\r\n");
    }
    body.extend(format!("--{boundary}--\r\n").bytes());
    let response = reqwest::Client::new()
        .post(url)
        .header(
            "content-type",
            format!("multipart/form-data; boundary={boundary}"),
        )
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), 200);
    let answer = response.json().await.unwrap();
    let _ = stop.send(());
    server.await.unwrap().unwrap();
    answer
}

#[tokio::test]
async fn import_colmap_prints_the_http_answer() {
    let (status, stdout, stderr) = run(&["import", "colmap", COLMAP_TEXT]);
    assert!(status.success(), "{stderr}");
    let printed: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(printed, http_import(COLMAP_TEXT).await);

    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("request.json");
    let (status, stdout, stderr) = run(&[
        "import",
        "colmap",
        COLMAP_TEXT,
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(status.success() && stdout.is_empty(), "{stderr}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(written, printed);
}

#[test]
fn import_colmap_names_a_missing_directory_and_a_broken_file() {
    let (status, stdout, stderr) = run(&["import", "colmap", "no/such/model"]);
    assert!(!status.success() && stdout.is_empty());
    assert!(
        stderr.contains("no/such/model: no cameras.bin or cameras.txt"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    let dir = tempfile::tempdir().unwrap();
    for file in ["cameras.txt", "images.txt", "points3D.txt"] {
        std::fs::copy(format!("{COLMAP_TEXT}/{file}"), dir.path().join(file)).unwrap();
    }
    let images = dir.path().join("images.txt");
    let mut text = std::fs::read_to_string(&images).unwrap();
    text.push_str("99 1 0 0 0 0 0 0 1\n");
    std::fs::write(&images, text).unwrap();
    let (status, _, stderr) = run(&["import", "colmap", dir.path().to_str().unwrap()]);
    assert_eq!(status.code(), Some(1), "{stderr}");
    let want = format!("{}: images.txt: line ", dir.path().display());
    assert!(stderr.contains(&want), "{stderr}");
}

/// A small two-view request (`ok` points, camera 1 named `right`).
fn small_request() -> serde_json::Value {
    let camera = |id: &str, x: f64| {
        serde_json::json!({"id": id, "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
            "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "center": [x, 0.0, -5.0]})
    };
    let points: Vec<serde_json::Value> = (0..4)
        .map(|i| {
            let (x, y, z) = (0.1 * i as f64, -0.2, 0.3 * i as f64 + 5.0);
            let pixel = |c: f64| [300.0 * (x - c) / z + 320.0, 300.0 * y / z + 240.0];
            serde_json::json!({"id": format!("p{i}"), "observations": [
                {"camera": 0, "pixel": pixel(0.0)}, {"camera": "right", "pixel": pixel(1.0)}]})
        })
        .collect();
    serde_json::json!({"cameras": [camera("left", 0.0), camera("right", 1.0)], "points": points,
        "methods": ["midpoint", "l2"]})
}

fn trilab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("trilab runs")
}

#[tokio::test]
async fn triangulate_gives_the_json_of_the_http_endpoint() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.json");
    let request = small_request();
    std::fs::write(&path, request.to_string()).unwrap();
    let mut config = trilab::api::Config::new("127.0.0.1:0".parse().unwrap(), dir.path());
    config.workers = 1;
    let app = trilab::api::App::build(config).await.expect("app builds");
    let url = format!("http://127.0.0.1:{}/v1/triangulate", app.port());
    let server = tokio::spawn(app.run_until(std::future::pending::<()>()));
    let expected: serde_json::Value = reqwest::Client::new()
        .post(url)
        .json(&request)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    server.abort();
    let output = trilab(&["triangulate", path.to_str().unwrap()]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(got, expected);
    let only_l2 = trilab(&["triangulate", path.to_str().unwrap(), "--methods", "l2"]);
    let got: serde_json::Value = serde_json::from_slice(&only_l2.stdout).unwrap();
    assert_eq!(got["results"].as_array().unwrap().len(), 1);
    assert_eq!(got["results"][0], expected["results"][1]);
}

#[test]
fn triangulate_writes_a_ply_file_with_out() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.json");
    std::fs::write(&path, small_request().to_string()).unwrap();
    let out = dir.path().join("points.ply");
    let args = [
        "triangulate",
        path.to_str().unwrap(),
        "--format",
        "ply",
        "--method",
        "l2",
        "--out",
        out.to_str().unwrap(),
    ];
    let output = trilab(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let ply = std::fs::read(&out).unwrap();
    assert!(ply.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    let text = String::from_utf8_lossy(&ply);
    assert!(text.contains("element vertex 4\n"), "{text}");
    // two methods and no --method: the error names the flag and the methods
    let no_method = trilab(&[args[0], args[1], args[2], args[3], args[6], args[7]]);
    let stderr = String::from_utf8_lossy(&no_method.stderr);
    assert_eq!(no_method.status.code(), Some(1));
    assert!(stderr.contains("one of midpoint, l2"), "{stderr}");
}

#[test]
fn triangulate_errors_name_the_file_and_the_pointer() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.json");
    let mut request = small_request();
    request["cameras"][1] = serde_json::json!({"model": "OPENCV", "params": [300.0, 300.0, 320.0, 240.0, 0.1],
        "width": 640, "height": 480, "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "center": [1.0, 0.0, -5.0]});
    std::fs::write(&path, request.to_string()).unwrap();
    let file = path.to_str().unwrap();
    let output = trilab(&["triangulate", file]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr.contains(&format!("{file}: /cameras/1/params: OPENCV takes 8 params")),
        "{stderr}"
    );
    std::fs::write(&path, "{\"cameras\": [\n  {\"rotation\": 3}]}").unwrap();
    let output = trilab(&["triangulate", file]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&format!("{file}: /cameras/0/rotation: invalid type"))
            && stderr.contains("line 2 column"),
        "{stderr}"
    );
}

#[test]
fn dataset_list_names_every_bundled_scene_with_its_views_and_tracks() {
    let (status, stdout, stderr) = run(&["dataset", "list"]);
    assert!(status.success(), "{stderr}");
    let ids: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(ids, trilab::datasets::bundled_ids());
    for line in stdout.lines() {
        let id = line.split_whitespace().next().unwrap();
        let dataset = trilab::datasets::bundled(id).unwrap();
        let counts = format!(
            "{} views, {} tracks: {}",
            dataset.cameras.len(),
            dataset.tracks.len(),
            dataset.info.name
        );
        assert!(line.ends_with(&counts), "{line}");
    }
}

#[test]
fn dataset_build_of_an_unknown_scene_asks_for_its_citation() {
    let (status, _, stderr) = run(&[
        "dataset",
        "build",
        "my-scene",
        "--images",
        "absent/images",
        "--cameras",
        "absent/cameras",
        "--views",
        "0000,0001",
    ]);
    assert!(!status.success());
    assert!(
        stderr.contains("dataset my-scene is not a known scene")
            && stderr.contains("fountain-p11, herz-jesus-p8, castle-p19")
            && stderr.contains("pass --citation"),
        "{stderr}"
    );
}
