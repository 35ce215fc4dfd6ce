//! Speed of `sfm::bundle_adjustment::adjust` to convergence (default options, on rayon's
//! pool; `RAYON_NUM_THREADS=1` for one thread):
//! 3 cameras x 20 points, every point in every view; and a Fountain-P11-sized problem, 11
//! cameras x 5000 points, each point seen by 2 to 5 neighbouring cameras (3.5 on average;
//! Fountain-P11's tracks average 3.3). Pinhole cameras on an arc, 0.5 px noise, the start
//! off by about 0.01 rad and 1 % of the scene.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::hint::black_box;
use trilab::geometry::{Camera, Intrinsics, Pose, rotation};
use trilab::sfm::bundle_adjustment::{
    BundleAdjustmentOptions, BundleAdjustmentProblem, Observation, adjust,
};

fn problem(
    cameras: usize,
    points: usize,
    track: (usize, usize),
    seed: u64,
) -> BundleAdjustmentProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.5).unwrap();
    let k = Intrinsics::new(800.0, 800.0, 320.0, 240.0);
    let truth: Vec<Camera> = (0..cameras)
        .map(|j| {
            let angle = -0.8 + 1.6 * j as f64 / (cameras - 1) as f64;
            let center = Vector3::new(8.0 * angle.sin(), -8.0 * angle.cos(), 0.5);
            Camera::look_at(k, center, Vector3::zeros(), Vector3::z()).unwrap()
        })
        .collect();
    let true_points: Vec<Vector3<f64>> = (0..points)
        .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.5..1.5)))
        .collect();
    let mut observations = Vec::new();
    for (i, point) in true_points.iter().enumerate() {
        let length = rng.random_range(track.0..=track.1).min(cameras);
        let first = rng.random_range(0..=cameras - length);
        for (j, camera) in truth.iter().enumerate().skip(first).take(length) {
            let pixel = camera.project(point).unwrap()
                + Vector2::new(noise.sample(&mut rng), noise.sample(&mut rng));
            observations.push(Observation::new(j, i, pixel));
        }
    }
    let mut gaussian = |sigma: f64| Normal::new(0.0, sigma).unwrap().sample(&mut rng);
    let start: Vec<Camera> = truth
        .iter()
        .map(|c| {
            let w = Vector3::new(gaussian(0.01), gaussian(0.01), gaussian(0.01));
            let center = c.center() + Vector3::new(gaussian(0.03), gaussian(0.03), gaussian(0.03));
            Camera::new(
                k,
                Pose::from_center(rotation::exp(&w) * c.cam_from_world().rotation, center),
            )
            .unwrap()
        })
        .collect();
    let start_points = true_points
        .iter()
        .map(|p| p + Vector3::new(gaussian(0.03), gaussian(0.03), gaussian(0.03)))
        .collect();
    BundleAdjustmentProblem::from_pinhole(&start, start_points, observations)
}

fn bench(c: &mut Criterion) {
    let options = BundleAdjustmentOptions::default();
    let small = problem(3, 20, (3, 3), 1);
    let large = problem(11, 5000, (2, 5), 2);
    for (name, p) in [
        ("3 cameras x 20 points", &small),
        ("11 cameras x 5000 points", &large),
    ] {
        let report = adjust(p, &options).unwrap().report;
        println!("{name}: {} observations, {report:?}", p.observations.len());
    }
    let mut group = c.benchmark_group("bundle_adjustment");
    group.bench_function("3 cameras x 20 points", |b| {
        b.iter(|| adjust(black_box(&small), &options).unwrap())
    });
    group.sample_size(10);
    group.bench_function("11 cameras x 5000 points", |b| {
        b.iter(|| adjust(black_box(&large), &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
