//! Global L-infinity triangulation (`linf`, and `angular-linf` beyond two views) against
//! brute force of its own cost: on seeded small scenes no point of a dense 3D grid has a
//! lower largest error than the method's point; noise-free pixels give the exact point;
//! the reported optimality cost is the largest error recomputed at the point.

mod common;

use common::scenes::{observe, random_scene};
use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::Camera;
use trilab::triangulation::{
    Certificate, Method, Status, TriangulationOptions, View, triangulate_point,
};

fn reprojection_max(cameras: &[Camera], pixels: &[Vector2<f64>], point: &Vector3<f64>) -> f64 {
    cameras
        .iter()
        .zip(pixels)
        .map(|(camera, pixel)| {
            if camera.depth(point) <= 0.0 {
                return f64::INFINITY;
            }
            camera
                .project(point)
                .map_or(f64::INFINITY, |u| (u - pixel).norm())
        })
        .fold(0.0, f64::max)
}

fn angular_max_deg(cameras: &[Camera], pixels: &[Vector2<f64>], point: &Vector3<f64>) -> f64 {
    cameras
        .iter()
        .zip(pixels)
        .map(|(camera, pixel)| {
            let in_cam = camera.point_in_cam(point);
            if in_cam.z <= 0.0 {
                return f64::INFINITY;
            }
            let ray = camera.bearing_in_cam(pixel);
            ray.cross(&in_cam)
                .norm()
                .atan2(ray.dot(&in_cam))
                .to_degrees()
        })
        .fold(0.0, f64::max)
}

fn views<'a>(cameras: &'a [Camera], pixels: &[Vector2<f64>]) -> Vec<View<'a>> {
    cameras
        .iter()
        .zip(pixels)
        .map(|(c, p)| View::new(c, *p))
        .collect()
}

/// The least of `cost` over three nested 25^3 grids: a cube of 4 % of the nearest depth
/// around `centre`, then cubes of a tenth of the previous around the best grid point.
fn grid_minimum(cost: impl Fn(&Vector3<f64>) -> f64, centre: Vector3<f64>, depth: f64) -> f64 {
    let mut best = (cost(&centre), centre);
    let mut half = 0.04 * depth;
    for _ in 0..3 {
        let around = best.1;
        for i in 0..25 {
            for j in 0..25 {
                for k in 0..25 {
                    let step = |n: i32| half * (f64::from(n) - 12.0) / 12.0;
                    let x = around + Vector3::new(step(i), step(j), step(k));
                    let c = cost(&x);
                    if c < best.0 {
                        best = (c, x);
                    }
                }
            }
        }
        half *= 0.1;
    }
    best.0
}

#[test]
fn linf_is_never_costlier_than_a_dense_grid_and_reports_its_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let options = TriangulationOptions::default();
    let mut bisections = 0;
    for case in 0..200 {
        let n = 2 + case % 3;
        let (cameras, point) = random_scene(&mut rng, n);
        let sigma = rng.random_range(0.5..5.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        for method in [Method::Linf, Method::AngularLinf] {
            if method == Method::AngularLinf && n == 2 {
                continue;
            }
            let cost = |x: &Vector3<f64>| match method {
                Method::Linf => reprojection_max(&cameras, &pixels, x),
                _ => angular_max_deg(&cameras, &pixels, x),
            };
            let result = triangulate_point(method, &views(&cameras, &pixels), &options).unwrap();
            assert_eq!(
                result.status,
                Status::Ok,
                "case {case} {method}: {result:?}"
            );
            let position = result.position.unwrap();
            let value = cost(&position);
            let optimality = result.optimality.expect("linf reports its optimality");
            assert!(
                matches!(
                    optimality.certificate,
                    Certificate::Certified | Certificate::Bisection
                ),
                "case {case} {method}: {optimality:?}"
            );
            bisections += usize::from(optimality.certificate == Certificate::Bisection);
            assert!(
                (optimality.cost - value).abs() <= 1e-9 * value,
                "case {case} {method}: reported {} recomputed {value}",
                optimality.cost
            );
            let depth = cameras
                .iter()
                .map(|c| (c.center() - point).norm())
                .fold(f64::INFINITY, f64::min);
            let grid = grid_minimum(cost, point, depth);
            assert!(
                value <= grid * (1.0 + 1e-9),
                "case {case} {method}: {value} above the grid's {grid} ({optimality:?})"
            );
        }
    }
    println!("linf and angular-linf: {bisections} of 333 points needed the bisection");
}

#[test]
fn noise_free_pixels_give_the_exact_point() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let options = TriangulationOptions::default();
    for case in 0..200 {
        let n = 2 + case % 6;
        let (cameras, point) = random_scene(&mut rng, n);
        let pixels = observe(&mut rng, &cameras, &point, 0.0);
        for method in [Method::Linf, Method::AngularLinf] {
            let result = triangulate_point(method, &views(&cameras, &pixels), &options).unwrap();
            let position = result.position.unwrap();
            assert!(
                (position - point).norm() <= 1e-9 * point.norm().max(1.0),
                "case {case} {method}: {position} vs {point}"
            );
        }
    }
}
