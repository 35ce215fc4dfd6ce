//! The stages of a 100 000-point `POST /v1/triangulate` one by one, in-process and without
//! HTTP: where the end-to-end time of `benches/api.rs` goes.
//!
//! - `parse_json_split`: the body into a request as the route parses it (the `points`
//!   array split and parsed in parallel);
//! - `parse_json_serde`: the same with serde_json alone, one thread;
//! - `parse_arrow`: the Arrow IPC body of the same points into a request;
//! - `triangulate`: validation, mid-point and every diagnostic;
//! - `serialise_json_full`, `serialise_json_position_status`: the response as JSON, every
//!   field or `position` and `status` only;
//! - `serialise_arrow`: the response as an Arrow IPC stream.
//!
//! Run: `cargo bench --bench api_stages`. The allocator is the server's (mimalloc), so each
//! stage allocates as it does in `trilab serve`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use trilab::api::Limits;
use trilab::api::dto::arrow_request::request_from_arrow;
use trilab::api::dto::arrow_response::write_arrow;
use trilab::api::dto::fields::{FieldName, Fields};
use trilab::api::dto::triangulate::TriangulateRequest;
use trilab::api::dto::triangulate_json::write_json;
use trilab::api::extract::{JsonBody, parse};
use trilab::api::usecase::triangulate::triangulate;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[path = "support/requests.rs"]
mod requests;
use requests::{arrow_body, body};

fn bench(c: &mut Criterion) {
    let json = body(100_000, 1);
    let arrow = arrow_body(&json);
    let limits = Limits::default();
    let request = TriangulateRequest::parse_large(&json).expect("the splitter takes the body");
    let columns = triangulate(&request, &limits, None).expect("a response");
    let views = columns.views();
    let response = columns.methods(&views);
    let position_status = Fields::of([FieldName::Position, FieldName::Status]);

    let mut group = c.benchmark_group("api_stages_100k");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("parse_json_split", |b| {
        b.iter(|| TriangulateRequest::parse_large(black_box(&json)).expect("parsed"));
    });
    group.bench_function("parse_json_serde", |b| {
        b.iter(|| parse::<TriangulateRequest>(black_box(&json)).expect("parsed"));
    });
    group.bench_function("parse_arrow", |b| {
        b.iter(|| request_from_arrow(black_box(&arrow), &limits).expect("parsed"));
    });
    group.bench_function("triangulate", |b| {
        b.iter(|| triangulate(black_box(&request), &limits, None).expect("triangulated"));
    });
    group.bench_function("serialise_json_full", |b| {
        b.iter(|| write_json(black_box(&response), Fields::ALL).expect("serialised"));
    });
    group.bench_function("serialise_json_position_status", |b| {
        b.iter(|| write_json(black_box(&response), position_status).expect("serialised"));
    });
    group.bench_function("serialise_arrow", |b| {
        b.iter(|| write_arrow(black_box(&response), Fields::ALL).expect("serialised"));
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
