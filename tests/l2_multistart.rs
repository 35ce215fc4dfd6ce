//! Multi-start N-view L2 against brute force of its own cost: on seeded three- and
//! four-view scenes, no point of a dense grid around the true point has a lower sum of
//! squared reprojection errors than the multi-start point, which is never costlier than
//! the single-start one.

mod common;

use common::scenes::{observe, random_scene};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::geometry::Camera;
use trilab::triangulation::{TriangulationOptions, View, l2_multistart};

fn cost(cameras: &[Camera], pixels: &[nalgebra::Vector2<f64>], point: &Vector3<f64>) -> f64 {
    cameras
        .iter()
        .zip(pixels)
        .map(|(camera, pixel)| {
            camera
                .project(point)
                .map_or(f64::INFINITY, |u| (u - pixel).norm_squared())
        })
        .sum()
}

#[test]
fn multi_start_l2_is_never_costlier_than_a_dense_grid_or_the_single_start() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let options = TriangulationOptions::default();
    for case in 0..40 {
        let views = 3 + case % 2;
        let (cameras, point) = random_scene(&mut rng, views);
        let pixels = observe(&mut rng, &cameras, &point, 2.0);
        let list: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let outcome = l2_multistart(&list, &options).expect("a well-conditioned scene");
        assert_eq!(outcome.starts, 1 + views * (views - 1) / 2, "case {case}");
        assert!(outcome.best_cost <= outcome.local_cost, "case {case}");
        assert_eq!(outcome.best_cost, cost(&cameras, &pixels, &outcome.best));
        // A 41^3 grid over a cube of 4 % of the point's depth around the true point (the
        // noisy minimum lies well inside it at 2 px), then a 41^3 grid over a cube of 1 %
        // of that around the best grid point.
        let depth = cameras
            .iter()
            .map(|c| (c.center() - point).norm())
            .fold(f64::INFINITY, f64::min);
        let mut best_grid = (f64::INFINITY, point);
        for (centre, half) in [(point, 0.04 * depth), (Vector3::zeros(), 0.0004 * depth)] {
            let centre = if half < 0.01 * depth {
                best_grid.1
            } else {
                centre
            };
            for i in 0..41 {
                for j in 0..41 {
                    for k in 0..41 {
                        let step = |n: i32| half * (f64::from(n) - 20.0) / 20.0;
                        let x = centre + Vector3::new(step(i), step(j), step(k));
                        let c = cost(&cameras, &pixels, &x);
                        if c < best_grid.0 {
                            best_grid = (c, x);
                        }
                    }
                }
            }
        }
        assert!(
            outcome.best_cost <= best_grid.0 * (1.0 + 1e-9) + 1e-12,
            "case {case}: multi-start cost {} above the grid's {}",
            outcome.best_cost,
            best_grid.0
        );
    }
}
