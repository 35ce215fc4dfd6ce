//! The requests that make a spawned server give each response the committed spec declares:
//! [`Servers::provoke`] answers one `(method, path, status, media)` of the spec with the
//! server's real answer, or `None` when no request can cause it (see
//! `openapi_examples::UNPROVOKED`).

use std::path::Path;
use std::time::Duration;

use reqwest::Method;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::common::app::{Store, TestApp};
use crate::common::bodies::two_view_request;

/// A server's answer: status, `Content-Type` and body.
#[derive(Debug)]
pub struct Answer {
    pub status: u16,
    pub content_type: String,
    pub body: Vec<u8>,
}

impl Answer {
    async fn of(response: reqwest::Response) -> Self {
        let status = response.status().as_u16();
        let content_type = response
            .headers()
            .get("content-type")
            .map(|value| value.to_str().unwrap().to_owned())
            .unwrap_or_default();
        let body = response.bytes().await.expect("body reads").to_vec();
        Self {
            status,
            content_type,
            body,
        }
    }

    /// An HTTP/1.1 answer read from a socket to its end (`Content-Length` bodies only).
    fn parse(raw: &[u8]) -> Self {
        let text = String::from_utf8_lossy(raw);
        let (head, body) = text.split_once("\r\n\r\n").expect("an HTTP answer");
        let status = head.split(' ').nth(1).unwrap().parse().unwrap();
        let content_type = head
            .lines()
            .find_map(|line| {
                let (name, value) = line.split_once(':')?;
                name.eq_ignore_ascii_case("content-type")
                    .then(|| value.trim().to_owned())
            })
            .unwrap_or_default();
        Self {
            status,
            content_type,
            body: body.as_bytes().to_vec(),
        }
    }
}

const BOUNDARY: &str = "trilab-examples-boundary";

/// The synthetic COLMAP fixture's three parts in `format` (`text` or `binary`).
fn colmap_parts(format: &str) -> Vec<(String, Vec<u8>)> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/colmap/synthetic")
        .join(format);
    let ext = if format == "text" { "txt" } else { "bin" };
    ["cameras", "images", "points3D"]
        .into_iter()
        .map(|stem| {
            let file = format!("{stem}.{ext}");
            (file.clone(), std::fs::read(folder.join(file)).unwrap())
        })
        .collect()
}

/// `multipart/form-data` of `(filename, bytes)` parts, each named by its file's stem.
fn multipart(parts: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut body = Vec::new();
    for (file, bytes) in parts {
        let name = file.split('.').next().unwrap();
        body.extend(
            format!(
                "--{BOUNDARY}\r\nContent-Disposition: form-data; name=\"{name}\"; \
                 filename=\"{file}\"\r\nContent-Type: application/octet-stream\r\n\r\n"
            )
            .bytes(),
        );
        body.extend(bytes);
        body.extend(b"\r\n");
    }
    body.extend(format!("--{BOUNDARY}--\r\n").bytes());
    body
}

/// A valid body of each operation that takes one, by path.
fn valid_body(path: &str, spec: &Value) -> Value {
    match path {
        "/v1/triangulate" | "/v1/triangulations" => {
            let mut request = two_view_request(3);
            request["methods"] = json!(["midpoint", "l2"]);
            request
        }
        "/v1/experiments" => json!({"preset": "fig3-position", "trials": 5, "seed": 3}),
        "/v1/reconstructions" => reconstruction_request(),
        "/v1/datasets" => spec["components"]["schemas"]["DatasetUploadDto"]["example"].clone(),
        other => panic!("no body for {other}"),
    }
}

/// Two cameras one unit apart looking down +z at 12 exact points, with their truth.
pub fn reconstruction_request() -> Value {
    let k = json!({"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0});
    let points: Vec<[f64; 3]> = (0..4)
        .flat_map(|x| (0..3).map(move |y| (x, y)))
        .map(|(x, y)| {
            let depth = f64::from((x + 2 * y) % 3);
            [
                f64::from(x) * 0.4 - 1.0,
                f64::from(y) * 0.5 - 0.6,
                4.0 + depth,
            ]
        })
        .collect();
    let pixel = |c: f64, p: &[f64; 3]| {
        json!([
            300.0 * (p[0] - c) / p[2] + 320.0,
            300.0 * p[1] / p[2] + 240.0
        ])
    };
    let tracks: Vec<Value> = points
        .iter()
        .map(|p| {
            json!({"observations": [{"camera": "a", "pixel": pixel(0.0, p)},
                                          {"camera": "b", "pixel": pixel(1.0, p)}]})
        })
        .collect();
    json!({"cameras": [{"id": "a", "intrinsics": k}, {"id": "b", "intrinsics": k}],
           "tracks": tracks, "methods": ["midpoint"], "ground_truth": {"points": points},
           "options": {"seed": 1}})
}

/// The body of `path` that the server refuses with a 422 of the kind its example shows.
fn invalid_body(path: &str, spec: &Value) -> Value {
    let mut body = valid_body(path, spec);
    match path {
        "/v1/triangulate" | "/v1/triangulations" => {
            body["cameras"][1]["rotation"] =
                json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
        }
        "/v1/experiments" => body["preset"] = json!("fig99"),
        "/v1/reconstructions" => {
            body["cameras"].as_array_mut().unwrap().truncate(1);
            body["tracks"] = json!([]);
        }
        "/v1/datasets" => body["tracks"]["tracks"][0]["observations"][1][0] = json!(9),
        other => panic!("no invalid body for {other}"),
    }
    body
}

/// The servers the responses need, each configured for some of them.
pub struct Servers {
    pub spec: Value,
    /// Defaults, with a succeeded triangulation job (two methods) and experiment job.
    main: TestApp,
    triangulation: String,
    experiment: String,
    /// No workers: a submitted job stays queued.
    idle: TestApp,
    /// No workers and room for one queued job, which it holds.
    full: TestApp,
    /// The job `full` holds.
    full_job: String,
    /// A bearer token configured.
    guarded: TestApp,
    /// A body limit of 4 KiB, a body read timeout of 0.3 s, a budget of 10 points in flight.
    tight: TestApp,
    /// Its store unwritable.
    broken: TestApp,
}

/// The submissions whose only 409 is a duplicate `Idempotency-Key` while the first is
/// being stored.
const IDEMPOTENT_SUBMISSIONS: [&str; 4] = [
    "/v1/triangulations",
    "/v1/reconstructions",
    "/v1/experiments",
    "/v1/jobs/{id}/rerun",
];

const RERUN: &str = "/v1/jobs/{id}/rerun";

impl Servers {
    pub async fn start(store: Store, spec: Value) -> Self {
        let main = TestApp::spawn(store).await;
        let triangulation = submit(
            &main,
            "/v1/triangulations",
            &valid_body("/v1/triangulations", &spec),
        )
        .await;
        let experiment = submit(
            &main,
            "/v1/experiments",
            &valid_body("/v1/experiments", &spec),
        )
        .await;
        for id in [&triangulation, &experiment] {
            let job = main.wait_until_finished(id).await;
            assert_eq!(job["status"], "succeeded", "{job}");
        }
        let idle = TestApp::spawn_with(store, |c| c.workers = 0).await;
        let full = TestApp::spawn_with(store, |c| {
            c.workers = 0;
            c.limits.max_queued_jobs = 1;
        })
        .await;
        let full_job = submit(&full, "/v1/triangulations", &two_view_request(1)).await;
        let guarded = TestApp::spawn_with(store, |c| {
            c.tokens = ["s3cret", "read:reader", "write:writer"]
                .map(|t| t.parse().unwrap())
                .into();
        })
        .await;
        let tight = TestApp::spawn_with(store, |c| {
            c.limits.max_body_bytes = 4096;
            c.limits.max_points_in_flight = 10;
            c.connections.body_read_timeout = Duration::from_millis(300);
        })
        .await;
        let broken = TestApp::spawn(store).await;
        broken.break_store().await;
        Self {
            spec,
            main,
            triangulation,
            experiment,
            idle,
            full,
            full_job,
            guarded,
            tight,
            broken,
        }
    }

    /// The answer to the request that should give `status` with `media` at `method path`
    /// (the spec's path template), or `None` when no request can.
    pub async fn provoke(
        &self,
        method: &str,
        path: &str,
        status: u16,
        media: &str,
    ) -> Option<Answer> {
        let unknown_job = "3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11";
        let main = &self.main;
        let has_body = self.spec["paths"][path][method]
            .get("requestBody")
            .is_some();
        let http = Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
        let concrete = |job: &str| path.replace("{id}", job).replace("{file}", "nothing.svg");
        let answer = match (status, has_body) {
            (401, _) => {
                let target = concrete(unknown_job);
                let response = self
                    .guarded
                    .client
                    .request(http, format!("{}{target}", self.guarded.address))
                    .send()
                    .await
                    .unwrap();
                Answer::of(response).await
            }
            (403, _) => {
                // A token with the other scope than the one the request needs.
                let token = if method == "get" { "writer" } else { "reader" };
                let target = concrete(unknown_job);
                let response = self
                    .guarded
                    .client
                    .request(http, format!("{}{target}", self.guarded.address))
                    .bearer_auth(token)
                    .send()
                    .await
                    .unwrap();
                Answer::of(response).await
            }
            (406, _) => {
                // An `Accept` the route cannot answer in.
                let target = if path.ends_with("/result") {
                    concrete(&self.triangulation)
                } else {
                    path.to_owned()
                };
                let mut request = main
                    .client
                    .request(http, format!("{}{target}", main.address))
                    .header("accept", "text/csv");
                if has_body {
                    request = request.json(&valid_body(path, &self.spec));
                }
                Answer::of(request.send().await.unwrap()).await
            }
            (400 | 408 | 413 | 415 | 422 | 429, true) if path == RERUN => {
                return Some(self.rerun(status).await);
            }
            (400, true) if path == "/v1/imports/colmap" => {
                let content_type = format!("multipart/form-data; boundary={BOUNDARY}");
                Answer::of(
                    main.post_raw(path, Some(&content_type), b"not multipart".to_vec())
                        .await,
                )
                .await
            }
            (400, true) => {
                Answer::of(
                    main.post_raw(path, Some("application/json"), b"{".to_vec())
                        .await,
                )
                .await
            }
            (408, true) => self.too_slow(path).await,
            (413, true) => {
                let content_type = if path == "/v1/imports/colmap" {
                    format!("multipart/form-data; boundary={BOUNDARY}")
                } else {
                    "application/json".to_owned()
                };
                Answer::of(
                    self.tight
                        .post_raw(path, Some(&content_type), vec![b' '; 10_000])
                        .await,
                )
                .await
            }
            (415, true) => {
                Answer::of(
                    main.post_raw(path, Some("text/plain"), b"{}".to_vec())
                        .await,
                )
                .await
            }
            (422, true) if path == "/v1/imports/colmap" => {
                let mut parts = colmap_parts("binary");
                parts[1].1.truncate(1000);
                let content_type = format!("multipart/form-data; boundary={BOUNDARY}");
                Answer::of(
                    main.post_raw(path, Some(&content_type), multipart(&parts))
                        .await,
                )
                .await
            }
            (422, true) => {
                Answer::of(
                    main.request(http, path, Some(&invalid_body(path, &self.spec)))
                        .await,
                )
                .await
            }
            (429, true) => {
                Answer::of(
                    self.full
                        .request(http, path, Some(&valid_body(path, &self.spec)))
                        .await,
                )
                .await
            }
            (503, true) if path == "/v1/triangulate" => {
                let budget = self.tight.budget.clone().unwrap();
                let _in_flight = budget.admit(6).unwrap();
                Answer::of(self.tight.post_triangulate(&two_view_request(6)).await).await
            }
            (503, false) if path == "/ready" => Answer::of(self.broken.get_ready().await).await,
            (200..=202, _) => return self.success(method, path, media).await,
            (404, _) => {
                let target = if path.starts_with("/v1/datasets/") {
                    "/v1/datasets/fountain-p12".to_owned()
                } else {
                    concrete(unknown_job)
                };
                Answer::of(main.request(http, &target, None).await).await
            }
            (409, _) if IDEMPOTENT_SUBMISSIONS.contains(&path) => return None,
            (409, _) => return Some(self.conflict(method, path).await),
            (400, false) if path == "/v1/jobs" => Answer::of(main.get_jobs("limit=0").await).await,
            (400, false) if path == "/v1/jobs/{id}/result" => {
                let target = format!("{}?format=xyz", concrete(&self.triangulation));
                Answer::of(main.request(http, &target, None).await).await
            }
            (422, false) if path == "/v1/jobs/{id}/result" => {
                let target = format!("{}?format=csv", concrete(&self.triangulation));
                Answer::of(main.request(http, &target, None).await).await
            }
            _ => return None,
        };
        Some(answer)
    }

    /// The 409 of `method path`.
    async fn conflict(&self, method: &str, path: &str) -> Answer {
        let main = &self.main;
        match (method, path) {
            ("post", "/v1/datasets") => {
                let body = valid_body(path, &self.spec);
                main.post_dataset(&body).await;
                Answer::of(main.post_dataset(&body).await).await
            }
            ("delete", "/v1/datasets/{id}") => {
                Answer::of(main.delete_dataset("fountain-p11").await).await
            }
            ("post", "/v1/jobs/{id}/cancel") => {
                Answer::of(main.post_job_cancel(&self.triangulation).await).await
            }
            ("delete", "/v1/jobs/{id}") => {
                let queued = submit(&self.idle, "/v1/triangulations", &two_view_request(1)).await;
                Answer::of(self.idle.delete_job(&queued).await).await
            }
            ("get", "/v1/jobs/{id}/result") => {
                let queued = submit(&self.idle, "/v1/triangulations", &two_view_request(1)).await;
                Answer::of(self.idle.get_job_result(&queued).await).await
            }
            other => panic!("no conflict known for {other:?}"),
        }
    }

    /// The success of `method path` in `media`.
    async fn success(&self, method: &str, path: &str, media: &str) -> Option<Answer> {
        let main = &self.main;
        let http = Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
        let download = match media {
            "text/csv; charset=utf-8" => "?format=csv&method=l2",
            "application/x-ply" => "?format=ply&method=l2",
            "application/zip" => "?format=colmap&method=l2",
            "application/vnd.apache.arrow.stream" => "?format=arrow",
            _ => "",
        };
        let response = match path {
            "/v1/imports/colmap" => {
                let content_type = format!("multipart/form-data; boundary={BOUNDARY}");
                main.post_raw(path, Some(&content_type), multipart(&colmap_parts("text")))
                    .await
            }
            "/v1/triangulate" => {
                let body = valid_body(path, &self.spec);
                main.request(http, &format!("{path}{download}"), Some(&body))
                    .await
            }
            "/v1/datasets" if method == "post" => {
                let mut body = valid_body(path, &self.spec);
                body["dataset"]["id"] = json!("examples-upload");
                body["tracks"]["dataset"] = json!("examples-upload");
                main.post_dataset(&body).await
            }
            "/v1/triangulations" | "/v1/experiments" | "/v1/reconstructions" => {
                main.request(http, path, Some(&valid_body(path, &self.spec)))
                    .await
            }
            "/v1/jobs/{id}/cancel" => {
                let queued = submit(&self.idle, "/v1/triangulations", &two_view_request(1)).await;
                self.idle.post_job_cancel(&queued).await
            }
            "/v1/jobs/{id}/figures/{file}" => {
                let extension = if media == "image/png" { "png" } else { "svg" };
                let figures: Value = main
                    .get_job_figures(&self.experiment)
                    .await
                    .json()
                    .await
                    .unwrap();
                let name = figures[0]["name"]
                    .as_str()
                    .expect("the experiment has figures");
                main.get_job_figure_file(&self.experiment, &format!("{name}.{extension}"))
                    .await
            }
            "/v1/datasets/{id}" => main.get_dataset("fountain-p11").await,
            "/v1/jobs/{id}/input" if media == crate::arrow::ARROW => {
                // The stored stream of a job submitted as one (queued: stored at once).
                let body = crate::arrow::arrow_body(&crate::arrow::request(3, false));
                let submitted =
                    crate::arrow::post(&self.idle, "/v1/triangulations", media, "*/*", body).await;
                let job: Value = submitted.json().await.unwrap();
                let target = path.replace("{id}", job["id"].as_str().unwrap());
                crate::arrow::get(&self.idle, &target, media).await
            }
            _ if path.contains("{id}") => {
                let job = if path.ends_with("/result") {
                    &self.triangulation
                } else {
                    &self.experiment
                };
                let target = format!("{}{download}", path.replace("{id}", job));
                main.request(http, &target, None).await
            }
            _ => main.request(http, path, None).await,
        };
        Some(Answer::of(response).await)
    }

    /// The answer of `POST /v1/jobs/{id}/rerun` with `status`, for a body the handler reads.
    async fn rerun(&self, status: u16) -> Answer {
        let at = |job: &str| RERUN.replace("{id}", job);
        let json = Some("application/json");
        let response = match status {
            400 => {
                self.main
                    .post_raw(&at(&self.triangulation), json, b"{".to_vec())
                    .await
            }
            408 => return self.too_slow(&at(&self.triangulation)).await,
            413 => {
                self.tight
                    .post_raw(&at(&self.triangulation), json, vec![b' '; 10_000])
                    .await
            }
            415 => {
                self.main
                    .post_raw(&at(&self.triangulation), Some("text/plain"), b"{}".to_vec())
                    .await
            }
            422 => {
                let cameras = invalid_body("/v1/triangulations", &self.spec)["cameras"].clone();
                let patch = json!({ "cameras": cameras });
                self.main
                    .request(Method::POST, &at(&self.triangulation), Some(&patch))
                    .await
            }
            429 => {
                self.full
                    .request(Method::POST, &at(&self.full_job), Some(&json!({})))
                    .await
            }
            other => panic!("no rerun answer known for {other}"),
        };
        Answer::of(response).await
    }

    /// A body of `path` that trickles in slower than the tight server's body read timeout.
    async fn too_slow(&self, path: &str) -> Answer {
        let address = self.tight.address.trim_start_matches("http://");
        let mut stream = TcpStream::connect(address).await.unwrap();
        let content_type = if path == "/v1/imports/colmap" {
            format!("multipart/form-data; boundary={BOUNDARY}")
        } else {
            "application/json".to_owned()
        };
        let head = format!(
            "POST {path} HTTP/1.1\r\nHost: trilab\r\nContent-Type: {content_type}\r\n\
             Content-Length: 100\r\n\r\n"
        );
        stream.write_all(head.as_bytes()).await.unwrap();
        stream.write_all(b"{\"a\"").await.unwrap();
        let mut raw = Vec::new();
        tokio::time::timeout(Duration::from_secs(20), stream.read_to_end(&mut raw))
            .await
            .expect("the server closes the connection")
            .ok();
        Answer::parse(&raw)
    }
}

/// Submits `body` to `path` and returns the job id.
async fn submit(app: &TestApp, path: &str, body: &Value) -> String {
    let response = app.request(Method::POST, path, Some(body)).await;
    assert_eq!(response.status(), 202, "{path}");
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}
