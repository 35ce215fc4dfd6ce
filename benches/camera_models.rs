//! Speed of the camera models: undistortion (`cam_from_img`, iterative and round-trip
//! checked) and projection (`img_from_cam`) per observation on one thread, over pixels
//! spread across the whole image.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use trilab::geometry::{CameraModel, Intrinsics};

const POINTS: usize = 1000;

/// The coefficients of tests/fixtures/camera_models (realistic calibrations).
fn models() -> Vec<(&'static str, CameraModel)> {
    let colmap = |name: &str, params: &[f64], w: u64, h: u64| {
        CameraModel::from_colmap(name, params, w, h).unwrap()
    };
    vec![
        (
            "PINHOLE",
            colmap("PINHOLE", &[1011.5, 1013.25, 641.3, 358.9], 1280, 720),
        ),
        (
            "SIMPLE_RADIAL",
            colmap("SIMPLE_RADIAL", &[1180.0, 801.2, 598.7, -0.087], 1600, 1200),
        ),
        (
            "OPENCV",
            colmap(
                "OPENCV",
                &[812.4, 815.1, 638.7, 361.2, -0.283, 0.092, 0.00121, -0.00083],
                1280,
                720,
            ),
        ),
        (
            "FULL_OPENCV",
            colmap(
                "FULL_OPENCV",
                &[
                    1105.0, 1107.3, 962.1, 538.4, -0.21, 0.061, 0.00092, -0.00061, -0.0062, 0.044,
                    0.0081, -0.0012,
                ],
                1920,
                1080,
            ),
        ),
        (
            "OPENCV_FISHEYE",
            colmap(
                "OPENCV_FISHEYE",
                &[610.0, 611.5, 640.3, 481.1, 0.062, -0.0148, 0.0021, -0.00041],
                1280,
                960,
            ),
        ),
        (
            "THIN_PRISM_FISHEYE",
            colmap(
                "THIN_PRISM_FISHEYE",
                &[
                    630.0, 631.2, 639.1, 480.7, 0.052, -0.0098, 0.00081, -0.00052, 0.0019,
                    -0.00031, 0.00061, -0.00042,
                ],
                1280,
                960,
            ),
        ),
        (
            "opencv_12",
            CameraModel::from_opencv(
                Intrinsics::new(812.4, 815.1, 638.7, 361.2),
                &[
                    0.217, 0.0105, 0.00098, -0.00071, 0.0011, 0.5, 0.06, 0.004, 0.0012, -0.0004,
                    -0.0009, 0.0003,
                ],
            )
            .unwrap(),
        ),
    ]
}

fn pixels(model: &CameraModel) -> Vec<Vector2<f64>> {
    let (w, h) = model.image_size().unwrap_or((1280, 720));
    let mut rng = ChaCha8Rng::seed_from_u64(w);
    (0..POINTS)
        .map(|_| {
            Vector2::new(
                rng.random_range(0.0..w as f64),
                rng.random_range(0.0..h as f64),
            )
        })
        .collect()
}

fn bench_camera_models(c: &mut Criterion) {
    let mut group = c.benchmark_group("camera_models");
    group.throughput(Throughput::Elements(POINTS as u64));
    for (name, model) in models() {
        let pixels = pixels(&model);
        group.bench_function(BenchmarkId::new("cam_from_img", name), |b| {
            b.iter(|| {
                let mut sum = Vector3::zeros();
                for pixel in &pixels {
                    sum += model.cam_from_img(black_box(pixel)).unwrap();
                }
                sum
            })
        });
        let rays: Vec<Vector3<f64>> = pixels
            .iter()
            .map(|p| model.cam_from_img(p).unwrap())
            .collect();
        group.bench_function(BenchmarkId::new("img_from_cam", name), |b| {
            b.iter(|| {
                let mut sum = Vector2::zeros();
                for ray in &rays {
                    sum += model.img_from_cam(black_box(ray)).unwrap();
                }
                sum
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_camera_models);
criterion_main!(benches);
