//! SIFT extraction and matching on the committed Fountain-P11 test pair (768 x 512).
//! Run with `cargo bench --features features --bench features`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use trilab::features::{GrayImage, LOWE_RATIO, SiftOptions, extract_sift, match_features};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fountain-pair");

fn bench_features(c: &mut Criterion) {
    let dir = Path::new(FIXTURE);
    let images: Vec<GrayImage> = ["0005.png", "0006.png"]
        .iter()
        .map(|f| GrayImage::open(&dir.join(f)).expect("fixture image"))
        .collect();
    let options = SiftOptions::default();
    let mut group = c.benchmark_group("features");
    group.sample_size(10);
    group.bench_function("sift_768x512_upsampled", |b| {
        b.iter(|| extract_sift(&images[0], &options).expect("sift"))
    });
    let features: Vec<_> = images
        .iter()
        .map(|i| extract_sift(i, &options).expect("sift"))
        .collect();
    group.bench_function(
        format!("match_{}x{}", features[0].len(), features[1].len()),
        |b| b.iter(|| match_features(&features[0], &features[1], LOWE_RATIO)),
    );
    group.finish();
}

criterion_group!(benches, bench_features);
criterion_main!(benches);
