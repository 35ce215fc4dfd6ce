//! Speed of the exact methods: two-view `l2` (Hartley-Sturm) and `l1`, N-view `l2`
//! (Levenberg-Marquardt), and the real-root finder, per point on one thread.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::hint::black_box;
use trilab::geometry::polynomial::real_roots;
use trilab::geometry::{Camera, Intrinsics};
use trilab::triangulation::{Method, TriangulationOptions, View};

const POINTS: usize = 1000;

fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let v = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
    v.normalize()
}

/// `POINTS` tracks of `views` cameras looking at a point at depth 2 to 50, focal 300 to
/// 1500 px, 1 px noise.
fn scenes(views: usize) -> Vec<(Vec<Camera>, Vec<Vector2<f64>>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(views as u64);
    (0..POINTS)
        .map(|_| {
            let point = Vector3::from_fn(|_, _| rng.random_range(-5.0..5.0));
            let depth = 2.0 * 25f64.powf(rng.random::<f64>());
            let axis = unit(&mut rng);
            let mut cameras = Vec::new();
            while cameras.len() < views {
                let center = point + (axis + unit(&mut rng) * 0.5).normalize() * depth;
                let f = rng.random_range(300.0..1500.0);
                let k = Intrinsics::new(f, f, 320.0, 240.0);
                if let Ok(camera) = Camera::look_at(k, center, point, unit(&mut rng))
                    && camera.depth(&point) > 0.0
                {
                    cameras.push(camera);
                }
            }
            let pixels = cameras
                .iter()
                .map(|c| {
                    let noise = Vector2::new(
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                    );
                    c.project(&point).unwrap() + noise
                })
                .collect();
            (cameras, pixels)
        })
        .collect()
}

fn bench_methods(c: &mut Criterion) {
    let options = TriangulationOptions::default();
    let mut group = c.benchmark_group("exact_triangulation");
    group.throughput(Throughput::Elements(POINTS as u64));
    for (method, views) in [
        (Method::L2, 2),
        (Method::L1, 2),
        (Method::L2, 3),
        (Method::L2, 10),
    ] {
        let tracks = scenes(views);
        group.bench_with_input(
            BenchmarkId::new(method.id(), format!("{views}_views")),
            &tracks,
            |b, tracks| {
                b.iter(|| {
                    for (cameras, pixels) in tracks {
                        let views: Vec<View<'_>> = cameras
                            .iter()
                            .zip(pixels)
                            .map(|(c, p)| View::new(c, *p))
                            .collect();
                        let _ = black_box(method.triangulate(black_box(&views), &options));
                    }
                })
            },
        );
    }
    group.finish();
}

fn bench_roots(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mut group = c.benchmark_group("real_roots");
    for degree in [6usize, 8, 10] {
        let polynomials: Vec<Vec<f64>> = (0..POINTS)
            .map(|_| {
                (0..=degree)
                    .map(|_| StandardNormal.sample(&mut rng))
                    .collect()
            })
            .collect();
        group.throughput(Throughput::Elements(POINTS as u64));
        group.bench_with_input(
            BenchmarkId::new("degree", degree),
            &polynomials,
            |b, polynomials| {
                b.iter(|| {
                    for p in polynomials {
                        let _ =
                            black_box(real_roots(black_box(p), f64::NEG_INFINITY, f64::INFINITY));
                    }
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench_methods, bench_roots);
criterion_main!(benches);
