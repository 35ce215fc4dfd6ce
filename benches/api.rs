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
use trilab::api::{App, Config};
use trilab::io::arrow::ARROW_STREAM as ARROW;

#[path = "support/requests.rs"]
mod requests;
use requests::{arrow_body, body};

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
