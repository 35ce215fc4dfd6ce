//! dlt against an independent oracle: the smallest right singular vector (nalgebra's SVD)
//! of the same conditioned rows, built here from the projection matrices.

mod common;

use common::scenes::{observe, random_scene};
use nalgebra::{DMatrix, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::Camera;
use trilab::triangulation::{Method, TriangulationOptions, View};

const CASES: usize = 1000;
/// Relative to the distance from the point to the nearest camera.
const TOLERANCE: f64 = 1e-9;

/// The SVD solution of the rows `x P3 - P1`, `y P3 - P2` of the normalised projections
/// `[R | t]` of the world centred on the mean centre and scaled by the RMS spread, each
/// view's rows scaled by `1 / sqrt(1 + x^2 + y^2)`.
fn svd_oracle(cameras: &[Camera], pixels: &[nalgebra::Vector2<f64>]) -> Vector3<f64> {
    let n = cameras.len() as f64;
    let mean = cameras.iter().map(|c| *c.center()).sum::<Vector3<f64>>() / n;
    let sigma = (cameras
        .iter()
        .map(|c| (c.center() - mean).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let mut a = DMatrix::zeros(2 * cameras.len(), 4);
    for (i, (camera, pixel)) in cameras.iter().zip(pixels).enumerate() {
        let k_inv = camera.intrinsics().matrix().try_inverse().unwrap();
        let x = k_inv * Vector3::new(pixel.x, pixel.y, 1.0);
        let (x, y) = (x.x / x.z, x.y / x.z);
        let pose = camera.cam_from_world();
        let mut p = nalgebra::Matrix3x4::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&pose.rotation);
        p.set_column(3, &((pose.rotation * mean + pose.translation) / sigma));
        let w = 1.0 / (1.0 + x * x + y * y).sqrt();
        a.set_row(2 * i, &((p.row(2) * x - p.row(0)) * w));
        a.set_row(2 * i + 1, &((p.row(2) * y - p.row(1)) * w));
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t.unwrap();
    let smallest = svd.singular_values.imin();
    let v = v_t.row(smallest);
    Vector3::new(v[0], v[1], v[2]) * (sigma / v[3]) + mean
}

#[test]
fn dlt_matches_the_svd_of_its_rows() {
    let options = TriangulationOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0xd17_0001);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let n = 2 + case % 9;
        let (cameras, point) = random_scene(&mut rng, n);
        let sigma = rng.random_range(0.0..5.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let dlt = Method::Dlt.triangulate(&views, &options).unwrap().point;
        let oracle = svd_oracle(&cameras, &pixels);
        let nearest = cameras
            .iter()
            .map(|c| (point - c.center()).norm())
            .fold(f64::INFINITY, f64::min);
        let error = (dlt - oracle).norm() / nearest;
        assert!(
            error <= TOLERANCE,
            "case {case} ({n} views): dlt off the SVD by {error:e}"
        );
        worst = worst.max(error);
    }
    println!("dlt: worst relative distance to the SVD oracle {worst:.2e}");
}
