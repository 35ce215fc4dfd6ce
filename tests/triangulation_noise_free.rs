//! Noise-free oracle: every method in `Method::ALL` returns the true point.

mod common;

use common::scenes::{observe, random_scene};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::triangulation::{Method, TriangulationOptions, View, ViewCount};

/// Relative tolerance: position error over the distance from the point to the nearest camera.
const TOLERANCE: f64 = 1e-9;
const SCENES: usize = 1000;

fn view_counts(method: Method) -> Vec<usize> {
    match method.info().views {
        ViewCount::Exactly(n) => vec![n],
        ViewCount::AtLeast(n) => (n.max(2)..=10).collect(),
    }
}

#[test]
fn every_method_returns_the_true_point_on_exact_data() {
    let options = TriangulationOptions::default();
    for &method in Method::ALL {
        let counts = view_counts(method);
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0001);
        let mut worst: f64 = 0.0;
        for scene in 0..SCENES {
            let views_in_scene = counts[scene % counts.len()];
            let (cameras, point) = random_scene(&mut rng, views_in_scene);
            let pixels = observe(&mut rng, &cameras, &point, 0.0);
            let views: Vec<View<'_>> = cameras
                .iter()
                .zip(&pixels)
                .map(|(camera, pixel)| View::new(camera, *pixel))
                .collect();
            let estimate = method
                .triangulate(&views, &options)
                .unwrap_or_else(|e| panic!("{method} scene {scene}: {e}"));
            let scale = cameras
                .iter()
                .map(|c| (point - c.center()).norm())
                .fold(f64::INFINITY, f64::min);
            let error = (estimate.point - point).norm() / scale;
            assert!(
                error <= TOLERANCE,
                "{method}, scene {scene}, {views_in_scene} views: relative error {error:e}"
            );
            assert!(
                estimate.converged,
                "{method} scene {scene} did not converge"
            );
            worst = worst.max(error);
        }
        println!("{method}: worst relative error {worst:.2e} over {SCENES} scenes");
    }
}
