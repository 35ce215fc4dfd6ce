//! Triangulation speed: ns per point on one thread for every method (two views) and for the
//! N-view methods on 3 and 10 views; batch throughput of one million two-view mid-point
//! points on rayon's pool (both cores).
//!
//! Run: `cargo bench --bench triangulation`.

#[path = "../tests/common/scenes.rs"]
#[allow(dead_code)]
mod scenes;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::{Camera, Intrinsics};
use trilab::triangulation::{
    Method, Observation, Track, TriangulationOptions, View, ViewCount, triangulate_positions,
    triangulate_tracks,
};

/// Distinct seeded scenes cycled through, so that branch predictors see varied data.
const SCENES: usize = 1024;

struct Scene {
    cameras: Vec<Camera>,
    pixels: Vec<Vector2<f64>>,
}

fn scenes(views: usize) -> Vec<Scene> {
    let mut rng = ChaCha8Rng::seed_from_u64(0xbe7c_0000 + views as u64);
    (0..SCENES)
        .map(|_| {
            let (cameras, point) = scenes::random_scene(&mut rng, views);
            let pixels = scenes::observe(&mut rng, &cameras, &point, 1.0);
            Scene { cameras, pixels }
        })
        .collect()
}

fn per_point(c: &mut Criterion, name: &str, methods: &[Method], views: usize) {
    let data = scenes(views);
    let all_views: Vec<Vec<View<'_>>> = data
        .iter()
        .map(|s| {
            s.cameras
                .iter()
                .zip(&s.pixels)
                .map(|(c, p)| View::new(c, *p))
                .collect()
        })
        .collect();
    let options = TriangulationOptions::default();
    let mut group = c.benchmark_group(name);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
    for &method in methods {
        group.bench_function(BenchmarkId::from_parameter(method.id()), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % SCENES;
                black_box(method.triangulate(black_box(&all_views[i]), &options))
            });
        });
    }
    group.finish();
}

fn two_views(c: &mut Criterion) {
    per_point(c, "two_view_ns_per_point", Method::ALL, 2);
}

fn n_views(c: &mut Criterion) {
    let n_view: Vec<Method> = Method::ALL
        .iter()
        .copied()
        .filter(|m| matches!(m.info().views, ViewCount::AtLeast(_)))
        .collect();
    per_point(c, "three_view_ns_per_point", &n_view, 3);
    per_point(c, "ten_view_ns_per_point", &n_view, 10);
}

/// One million two-view tracks over a ring of 16 cameras looking at the origin.
fn million_tracks() -> (Vec<Camera>, Vec<Track>) {
    let mut rng = ChaCha8Rng::seed_from_u64(0xba7c);
    let k = Intrinsics::new(800.0, 800.0, 640.0, 360.0);
    let cameras: Vec<Camera> = (0..16)
        .map(|i| {
            let angle = i as f64 * std::f64::consts::TAU / 64.0;
            let center = Vector3::new(-20.0 * angle.cos(), 20.0 * angle.sin(), 2.0);
            Camera::look_at(k, center, Vector3::zeros(), Vector3::z()).unwrap()
        })
        .collect();
    let tracks = (0..1_000_000)
        .map(|_| {
            let point = Vector3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            );
            let a = rng.random_range(0..16);
            let b = (a + rng.random_range(1..16)) % 16;
            let observations = [a, b]
                .iter()
                .map(|&camera| Observation {
                    camera,
                    pixel: cameras[camera].project(&point).unwrap()
                        + Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)),
                })
                .collect();
            Track { observations }
        })
        .collect();
    (cameras, tracks)
}

fn batch(c: &mut Criterion) {
    let (cameras, tracks) = million_tracks();
    let options = TriangulationOptions::default();
    let mut group = c.benchmark_group("batch_million_two_view_midpoint");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    group.throughput(Throughput::Elements(tracks.len() as u64));
    group.bench_function("triangulate_tracks", |b| {
        b.iter(|| {
            black_box(triangulate_tracks(
                &cameras,
                &tracks,
                Method::Midpoint,
                &options,
            ))
        })
    });
    group.bench_function("triangulate_positions", |b| {
        b.iter(|| {
            black_box(triangulate_positions(
                &cameras,
                &tracks,
                Method::Midpoint,
                &options,
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, two_views, n_views, batch);
criterion_main!(benches);
