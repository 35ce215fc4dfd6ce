//! Triangulating distorted two-view points against the same points seen through pinhole
//! cameras: `triangulate_tracks_through_lenses` (undistortion, the method, distorted-image
//! diagnostics, and for `l2` Levenberg-Marquardt on the true model) beside
//! `triangulate_tracks_with_uncertainty` on pinhole cameras of the same `K` and poses, per
//! point with diagnostics, on one thread (256 tracks, below the parallel threshold).
//!
//! Run: `cargo bench --bench lenses`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use trilab::geometry::{Camera, CameraModel, Intrinsics, LensCamera};
use trilab::triangulation::{
    BatchUncertainty, Method, Observation, Track, TriangulationOptions,
    triangulate_tracks_through_lenses, triangulate_tracks_with_uncertainty,
};

const TRACKS: usize = 256;

/// Two OPENCV cameras (the coefficients of tests/fixtures/camera_models) 1 m apart, 6 m
/// from the points, which fill most of the 1280 x 720 image.
fn scene() -> (Vec<LensCamera>, Vec<Track>, Vec<Track>) {
    let params = [812.4, 815.1, 638.7, 361.2, -0.283, 0.092, 0.00121, -0.00083];
    let k = Intrinsics::new(params[0], params[1], params[2], params[3]);
    let model = CameraModel::from_colmap("OPENCV", &params, 1280, 720).unwrap();
    let cameras: Vec<LensCamera> = [-0.5, 0.5]
        .iter()
        .map(|&x| {
            let pinhole = Camera::look_at(
                k,
                Vector3::new(x, 0.0, -6.0),
                Vector3::zeros(),
                -Vector3::y(),
            )
            .unwrap();
            LensCamera::new(model, *pinhole.cam_from_world()).unwrap()
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut distorted, mut pinhole) = (Vec::new(), Vec::new());
    while distorted.len() < TRACKS {
        let point = Vector3::new(
            rng.random_range(-3.5..3.5),
            rng.random_range(-2.0..2.0),
            rng.random_range(-1.0..1.0),
        );
        let noise = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let lens: Option<Vec<Observation>> = (0..2)
            .map(|c| {
                let pixel = cameras[c].project(&point).ok()?;
                Some(Observation {
                    camera: c,
                    pixel: pixel + noise,
                })
            })
            .collect();
        let plain: Option<Vec<Observation>> = (0..2)
            .map(|c| {
                let pixel = cameras[c].pinhole().project(&point)?;
                Some(Observation {
                    camera: c,
                    pixel: pixel + noise,
                })
            })
            .collect();
        if let (Some(lens), Some(plain)) = (lens, plain) {
            distorted.push(Track { observations: lens });
            pinhole.push(Track {
                observations: plain,
            });
        }
    }
    (cameras, distorted, pinhole)
}

fn two_view(c: &mut Criterion) {
    let (lenses, distorted, plain) = scene();
    let pinholes: Vec<Camera> = lenses.iter().map(|l| *l.pinhole()).collect();
    let options = TriangulationOptions::default();
    let none = BatchUncertainty::default();
    let mut group = c.benchmark_group("lenses_two_view_opencv");
    group.throughput(Throughput::Elements(TRACKS as u64));
    for method in [Method::Midpoint, Method::L2] {
        group.bench_with_input(
            BenchmarkId::new("pinhole", method.id()),
            &method,
            |b, &m| {
                b.iter(|| {
                    black_box(triangulate_tracks_with_uncertainty(
                        &pinholes, &plain, &none, m, &options,
                    ))
                })
            },
        );
        group.bench_with_input(
            BenchmarkId::new("distorted", method.id()),
            &method,
            |b, &m| {
                b.iter(|| {
                    black_box(triangulate_tracks_through_lenses(
                        &lenses, &distorted, &none, m, &options,
                    ))
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, two_view);
criterion_main!(benches);
