//! End-to-end speed of `POST /v1/triangulate` on loopback: the service runs in-process on
//! port 0 (as the integration tests spawn it) and a reqwest client posts pre-serialised
//! bodies, so each sample covers parsing, validation, triangulation, diagnostics and
//! serialisation of the response, and reading it back.
//!
//! - `triangulate_100k_midpoint`: 100 000 two-view points, `midpoint`;
//! - `triangulate_100k_midpoint_fields`: the same asking for `position,status` only;
//! - `triangulate_100k_midpoint_arrow`: the same points as an Arrow IPC stream in and out;
//! - `triangulate_1_point`: one two-view point, one request at a time (latency; throughput
//!   under concurrent requests is measured with wrk by `scripts/load-test.sh`).
//!
//! Run: `cargo bench --bench api`.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use trilab::api::{App, Config};
use trilab::io::arrow::{ObservationTable, write_observations};

const ARROW: &str = "application/vnd.apache.arrow.stream";

/// The Arrow body of a JSON body of [`body`]: its observations as rows, the rest as the
/// metadata's JSON.
fn arrow_body(json: &[u8]) -> Vec<u8> {
    let mut request: Value = serde_json::from_slice(json).expect("a body");
    let points = request["points"].take();
    let mut table = ObservationTable::default();
    for (i, point) in points.as_array().expect("points").iter().enumerate() {
        for observation in point["observations"].as_array().expect("observations") {
            table.point.push(i as u32);
            table
                .camera
                .push(observation["camera"].as_u64().expect("an index") as u32);
            table.u.push(observation["pixel"][0].as_f64().expect("u"));
            table.v.push(observation["pixel"][1].as_f64().expect("v"));
        }
    }
    request.as_object_mut().expect("an object").remove("points");
    table.request = Some(request.to_string());
    write_observations(&table).expect("a stream")
}

/// Two cameras one unit apart looking down +z at points 4 to 8 units away.
fn body(points: usize, seed: u64) -> Vec<u8> {
    let (f, cx, cy) = (800.0, 640.0, 480.0);
    let centers = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let cameras: Vec<Value> = centers
        .iter()
        .map(|center| {
            json!({
                "intrinsics": {"fx": f, "fy": f, "cx": cx, "cy": cy},
                "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                "center": center,
            })
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<Value> = (0..points)
        .map(|_| {
            let point = [
                rng.random_range(-1.5..2.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(4.0..8.0),
            ];
            let observations: Vec<Value> = centers
                .iter()
                .enumerate()
                .map(|(camera, center)| {
                    let z = point[2] - center[2];
                    let u = f * (point[0] - center[0]) / z + cx + rng.random_range(-0.5..0.5);
                    let v = f * (point[1] - center[1]) / z + cy + rng.random_range(-0.5..0.5);
                    json!({"camera": camera, "pixel": [u, v]})
                })
                .collect();
            json!({"observations": observations})
        })
        .collect();
    serde_json::to_vec(&json!({"cameras": cameras, "points": points, "methods": ["midpoint"]}))
        .expect("serialisable body")
}

fn bench(c: &mut Criterion) {
    let runtime = tokio::runtime::Runtime::new().expect("tokio runtime");
    let data_dir = tempfile::tempdir().expect("temporary directory");
    let base = runtime.block_on(async {
        let config = Config::new("127.0.0.1:0".parse().unwrap(), data_dir.path());
        let app = App::build(config).await.expect("app builds");
        let address = format!("http://127.0.0.1:{}/v1/triangulate", app.port());
        tokio::spawn(app.run_until(std::future::pending::<()>()));
        address
    });
    let client = reqwest::Client::new();
    let send = |query: &str, content_type: &'static str, accept: &'static str, body: Vec<u8>| {
        let request = client
            .post(format!("{base}{query}"))
            .header("content-type", content_type)
            .header("accept", accept)
            .body(body);
        async move {
            let response = request.send().await.expect("request sent");
            assert!(
                response.status().is_success(),
                "status {}",
                response.status()
            );
            response.bytes().await.expect("response body")
        }
    };
    let post = |body: Vec<u8>| send("", "application/json", "application/json", body);

    let mut group = c.benchmark_group("api");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(10));
    let large = body(100_000, 1);
    eprintln!(
        "100k-point request body: {:.1} MB",
        large.len() as f64 / 1e6
    );
    group.bench_function("triangulate_100k_midpoint", |b| {
        b.to_async(&runtime).iter(|| post(large.clone()));
    });
    group.bench_function("triangulate_100k_midpoint_fields", |b| {
        b.to_async(&runtime).iter(|| {
            send(
                "?fields=position,status",
                "application/json",
                "application/json",
                large.clone(),
            )
        });
    });
    let arrow = arrow_body(&large);
    eprintln!(
        "100k-point arrow request body: {:.1} MB",
        arrow.len() as f64 / 1e6
    );
    group.bench_function("triangulate_100k_midpoint_arrow", |b| {
        b.to_async(&runtime)
            .iter(|| send("", ARROW, ARROW, arrow.clone()));
    });
    group.sample_size(100);
    group.measurement_time(Duration::from_secs(5));
    let small = body(1, 2);
    group.bench_function("triangulate_1_point", |b| {
        b.to_async(&runtime).iter(|| post(small.clone()));
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
