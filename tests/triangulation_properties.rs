//! Properties: permuting the views leaves N-view results unchanged, and a similarity
//! transform of the world commutes with triangulation for every method.
//!
//! Every method here depends on the cameras only through the bearings (unchanged by a
//! similarity: the camera rotation absorbs the world rotation), the relative poses (the
//! baseline scales with the world) and scale-free thresholds; dlt conditions the world on
//! the mean and RMS spread of the centres, which makes it similarity-invariant too.

mod common;

use common::scenes::{observe, random_scene, unit_vector};
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::{Camera, Pose, rotation};
use trilab::triangulation::{Method, TriangulationOptions, View, ViewCount, parallax_deg};

/// Relative to the distance from the point to the nearest camera, divided by the square of
/// the parallax in radians (when below one radian): rounding moves a triangulated point along its rays by its
/// relative error over the parallax, and the linear methods' smallest singular values
/// close as its square (random scenes reach 0.3 degrees). Measured with the undivided
/// bound: dlt 1.1e-7 at 1.5 degrees and uncertainty 1.3e-8 at 1.3 degrees under a
/// similarity, about one run of the 64 cases in 60; dlt 4.3e-6 at 0.34 degrees.
const TOLERANCE: f64 = 1e-8;
/// N-view l2 is a Levenberg-Marquardt local optimum: two runs agree to its stopping rule
/// only (measured: 1.2e-8 on one seed of 64), so it gets a looser bound. So does a run that
/// stopped on a cost flat to rounding (`converged: false`): its point is determined only to
/// that flatness (measured: uncertainty, 1.4e-8 on a low-parallax pair, seed
/// 11141319745690039292, n = 2, one view order converged and the other not).
const ITERATIVE_TOLERANCE: f64 = 1e-6;

/// The parallax of the true point, radians (the bounds above are divided by its square).
fn parallax(cameras: &[Camera], point: &Vector3<f64>) -> f64 {
    let views: Vec<View<'_>> = cameras
        .iter()
        .map(|c| View::new(c, c.project(point).unwrap_or_default()))
        .collect();
    parallax_deg(&views, point).to_radians()
}

fn nearest(cameras: &[Camera], point: &Vector3<f64>) -> f64 {
    cameras
        .iter()
        .map(|c| (point - c.center()).norm())
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn permuting_views_leaves_n_view_results_unchanged(seed in any::<u64>(), n in 2usize..9) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (cameras, point) = random_scene(&mut rng, n);
        let pixels = observe(&mut rng, &cameras, &point, 2.0);
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut rng);
        let views: Vec<View<'_>> = cameras.iter().zip(&pixels).map(|(c, p)| View::new(c, *p)).collect();
        let permuted: Vec<View<'_>> = order.iter().map(|&i| views[i]).collect();
        let options = TriangulationOptions::default();
        for &method in Method::ALL {
            if !matches!(method.info().views, ViewCount::AtLeast(_)) {
                continue;
            }
            let a = method.triangulate(&views, &options).unwrap();
            let b = method.triangulate(&permuted, &options).unwrap();
            let error = (a.point - b.point).norm() / nearest(&cameras, &point);
            let stopped_flat = !(a.converged && b.converged);
            let bound = if method == Method::L2 || stopped_flat { ITERATIVE_TOLERANCE } else { TOLERANCE };
            let bound = bound / parallax(&cameras, &point).min(1.0).powi(2);
            prop_assert!(error <= bound, "{} moved by {:e} under {:?}", method, error, order);
        }
    }

    #[test]
    fn a_similarity_of_the_world_commutes_with_triangulation(seed in any::<u64>(), n in 2usize..6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (cameras, point) = random_scene(&mut rng, n);
        let pixels = observe(&mut rng, &cameras, &point, 2.0);
        let q = rotation::exp(&(unit_vector(&mut rng) * rng.random_range(0.0..3.0)));
        let s = 10f64.powf(rng.random_range(-2.0..2.0));
        let shift = unit_vector(&mut rng) * rng.random_range(0.0..100.0);
        let moved: Vec<Camera> = cameras
            .iter()
            .map(|c| {
                let r = c.cam_from_world().rotation * q.transpose();
                Camera::new(*c.intrinsics(), Pose::from_center(r, q * c.center() * s + shift)).unwrap()
            })
            .collect();
        let options = TriangulationOptions::default();
        for &method in Method::ALL {
            let m = if method.info().views.accepts(n) { n } else { 2 };
            let views: Vec<View<'_>> = cameras[..m].iter().zip(&pixels).map(|(c, p)| View::new(c, *p)).collect();
            let moved_views: Vec<View<'_>> = moved[..m].iter().zip(&pixels).map(|(c, p)| View::new(c, *p)).collect();
            let a = method.triangulate(&views, &options).unwrap();
            let b = method.triangulate(&moved_views, &options).unwrap();
            let error = (q * a.point * s + shift - b.point).norm() / (s * nearest(&cameras[..m], &point));
            let stopped_flat = !(a.converged && b.converged);
            let bound = if (method == Method::L2 && m > 2) || stopped_flat { ITERATIVE_TOLERANCE } else { TOLERANCE };
            let bound = bound / parallax(&cameras[..m], &point).min(1.0).powi(2);
            prop_assert!(error <= bound, "{} ({} views): similarity moved it by {:e}", method, m, error);
        }
    }
}
