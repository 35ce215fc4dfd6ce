//! Triangulation through lens models (`triangulate_tracks_through_lenses`): every method
//! on exact distorted pixels returns the true point; `l2` is a minimum of the squared
//! reprojection error in the distorted image; failures are a status, never a NaN; pinhole
//! lenses give the pinhole path's results bit for bit.

mod common;

use common::scenes::{random_scene_aimed, unit_vector};
use nalgebra::{Vector2, Vector3};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use trilab::geometry::{Camera, CameraModel, Intrinsics, LensCamera};
use trilab::triangulation::{
    BatchUncertainty, Method, Observation, Status, Track, TriangulationOptions, ViewCount,
    triangulate_tracks_through_lenses, triangulate_tracks_with_uncertainty,
};

/// A COLMAP model of each family, with coefficients of real lenses, on `K`'s numbers.
fn lens(index: usize, k: &Intrinsics) -> CameraModel {
    let (f, fy, cx, cy) = (k.fx, k.fy, k.cx, k.cy);
    let (name, params): (&str, Vec<f64>) = match index % 9 {
        0 => ("SIMPLE_RADIAL", vec![f, cx, cy, -0.12]),
        1 => ("RADIAL", vec![f, cx, cy, -0.21, 0.05]),
        2 => ("OPENCV", vec![f, fy, cx, cy, -0.28, 0.09, 0.0012, -0.0007]),
        3 => (
            "FULL_OPENCV",
            vec![
                f, fy, cx, cy, -0.31, 0.11, 0.001, -0.0005, 0.012, 0.05, 0.01, 0.002,
            ],
        ),
        4 => (
            "OPENCV_FISHEYE",
            vec![f, fy, cx, cy, 0.05, -0.012, 0.002, -0.0003],
        ),
        5 => ("SIMPLE_RADIAL_FISHEYE", vec![f, cx, cy, 0.05]),
        6 => ("RADIAL_FISHEYE", vec![f, cx, cy, 0.04, -0.005]),
        7 => (
            "THIN_PRISM_FISHEYE",
            vec![
                f, fy, cx, cy, 0.04, -0.006, 0.0009, -0.0004, 0.001, -0.0002, 0.0007, -0.0003,
            ],
        ),
        _ => ("PINHOLE", vec![f, fy, cx, cy]),
    };
    CameraModel::from_colmap(name, &params, 640, 480).expect("valid model")
}

/// `views` cameras with lenses around a point that each images up to about 20 degrees off
/// its axis (where the lenses distort by several pixels), depth 2 to 50.
fn lens_scene(rng: &mut impl Rng, views: usize) -> (Vec<LensCamera>, Vector3<f64>) {
    loop {
        let (cameras, point) = random_scene_aimed(rng, views, 0.35);
        let lensed: Vec<LensCamera> = cameras
            .iter()
            .map(|c| {
                let model = lens(rng.random_range(0..9), c.intrinsics());
                LensCamera::new(model, *c.cam_from_world()).expect("valid pose")
            })
            .collect();
        if lensed.iter().all(|c| c.project(&point).is_ok()) {
            return (lensed, point);
        }
    }
}

fn track(cameras: &[LensCamera], point: &Vector3<f64>, rng: &mut impl Rng, sigma: f64) -> Track {
    let observations = cameras
        .iter()
        .enumerate()
        .map(|(camera, lens)| {
            let noise = Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng));
            Observation {
                camera,
                pixel: lens.project(point).expect("in view") + noise * sigma,
            }
        })
        .collect();
    Track { observations }
}

fn view_counts(method: Method) -> Vec<usize> {
    match method.info().views {
        ViewCount::Exactly(n) => vec![n],
        ViewCount::AtLeast(n) => (n.max(2)..=6).collect(),
    }
}

/// Sum of squared distorted-image reprojection errors, as a reader of the model would
/// compute it.
fn distorted_cost(cameras: &[LensCamera], track: &Track, point: &Vector3<f64>) -> f64 {
    track
        .observations
        .iter()
        .map(|o| match cameras[o.camera].project(point) {
            Ok(pixel) => (pixel - o.pixel).norm_squared(),
            Err(_) => f64::INFINITY,
        })
        .sum()
}

#[test]
fn every_method_returns_the_true_point_from_exact_distorted_pixels() {
    let options = TriangulationOptions::default();
    for &method in Method::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(0x1e25_0001);
        let mut worst: f64 = 0.0;
        for (scene, views) in view_counts(method)
            .into_iter()
            .cycle()
            .take(200)
            .enumerate()
        {
            let (cameras, point) = lens_scene(&mut rng, views);
            let track = track(&cameras, &point, &mut rng, 0.0);
            let result = triangulate_tracks_through_lenses(
                &cameras,
                std::slice::from_ref(&track),
                &BatchUncertainty::default(),
                method,
                &options,
            )
            .remove(0)
            .unwrap_or_else(|e| panic!("{method} scene {scene}: {e}"));
            let position = result
                .position
                .unwrap_or_else(|| panic!("{method} scene {scene}: {:?}", result.status));
            let nearest = cameras
                .iter()
                .map(|c| (c.pinhole().center() - point).norm())
                .fold(f64::INFINITY, f64::min);
            let error = (position - point).norm() / nearest;
            worst = worst.max(error);
            for view in &result.views {
                let px = view.reprojection_error_px.expect("the point has a pixel");
                assert!(
                    px < 1e-6,
                    "{method} scene {scene}: {px} px in the distorted image"
                );
            }
        }
        assert!(worst < 1e-8, "{method}: relative error {worst:e}");
    }
}

#[test]
fn l2_is_a_minimum_of_the_distorted_reprojection_error() {
    let options = TriangulationOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0x1e25_0002);
    for scene in 0..300 {
        let (cameras, point) = lens_scene(&mut rng, 2 + scene % 5);
        let track = track(&cameras, &point, &mut rng, 1.0);
        let tracks = std::slice::from_ref(&track);
        let run = |method| {
            triangulate_tracks_through_lenses(
                &cameras,
                tracks,
                &BatchUncertainty::default(),
                method,
                &options,
            )
            .remove(0)
            .unwrap()
        };
        let l2 = run(Method::L2);
        assert_ne!(l2.status, Status::NotConverged, "scene {scene}");
        let x = l2.position.expect("a position");
        let cost = distorted_cost(&cameras, &track, &x);
        // Never above the linear and the pinhole-optimal points of the same rays.
        for other in [Method::Midpoint, Method::Dlt] {
            let y = run(other).position.unwrap();
            let other_cost = distorted_cost(&cameras, &track, &y);
            assert!(cost <= other_cost * (1.0 + 1e-12), "scene {scene}: {other}");
        }
        let undistorted: Vec<Camera> = cameras.iter().map(|c| *c.pinhole()).collect();
        let undistorted_track = Track {
            observations: track
                .observations
                .iter()
                .map(|o| Observation {
                    camera: o.camera,
                    pixel: cameras[o.camera].undistort_pixel(&o.pixel).unwrap(),
                })
                .collect(),
        };
        let pinhole_optimum = triangulate_tracks_with_uncertainty(
            &undistorted,
            std::slice::from_ref(&undistorted_track),
            &BatchUncertainty::default(),
            Method::L2,
            &options,
        )
        .remove(0)
        .unwrap()
        .position
        .unwrap();
        let pinhole_cost = distorted_cost(&cameras, &track, &pinhole_optimum);
        assert!(cost <= pinhole_cost * (1.0 + 1e-12), "scene {scene}");
        // A local minimum: no nearby point of the sphere around it is lower.
        let radius = 1e-5 * (x - cameras[0].pinhole().center()).norm();
        for _ in 0..24 {
            let nearby = x + unit_vector(&mut rng) * radius;
            let nearby_cost = distorted_cost(&cameras, &track, &nearby);
            assert!(
                cost <= nearby_cost + 1e-12 * cost.max(1e-12),
                "scene {scene}: {cost} > {nearby_cost}"
            );
        }
        // The reported reprojection errors are the distorted image's.
        for (view, observation) in l2.views.iter().zip(&track.observations) {
            let expected =
                (cameras[observation.camera].project(&x).unwrap() - observation.pixel).norm();
            assert_eq!(view.reprojection_error_px, Some(expected));
        }
    }
}

#[test]
fn a_pixel_that_cannot_be_undistorted_is_a_status_without_a_position() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x1e25_0003);
    let (cameras, point) = loop {
        let (cameras, point) = lens_scene(&mut rng, 2);
        let k = *cameras[0].pinhole().intrinsics();
        let pose = *cameras[0].pinhole().cam_from_world();
        let radial = LensCamera::new(lens(0, &k), pose).unwrap();
        if radial.project(&point).is_ok() {
            break (vec![radial, cameras[1]], point);
        }
    };
    let mut bad = track(&cameras, &point, &mut rng, 0.0);
    // SIMPLE_RADIAL with k = -0.12 folds at a normalised radius of 1.67, whose image is
    // 1.11: no ray of the model reaches a pixel further out.
    let k = cameras[0].pinhole().intrinsics();
    bad.observations[0].pixel = Vector2::new(k.cx + 1.2 * k.fx, k.cy);
    for &method in Method::ALL {
        if !method.info().views.accepts(2) {
            continue;
        }
        let result = triangulate_tracks_through_lenses(
            &cameras,
            std::slice::from_ref(&bad),
            &BatchUncertainty::default(),
            method,
            &TriangulationOptions::default(),
        )
        .remove(0)
        .unwrap();
        assert_eq!(result.status, Status::UndistortionFailed, "{method}");
        assert_eq!(result.position, None);
        assert!(result.views.is_empty() && result.parallax_deg.is_none());
    }
}

#[test]
fn pinhole_lenses_give_the_pinhole_results_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x1e25_0004);
    let options = TriangulationOptions {
        covariance: true,
        ..TriangulationOptions::default()
    };
    let (lensed, point) = lens_scene(&mut rng, 4);
    let cameras: Vec<Camera> = lensed.iter().map(|c| *c.pinhole()).collect();
    let pinholes: Vec<LensCamera> = cameras
        .iter()
        .copied()
        .map(LensCamera::from_pinhole)
        .collect();
    let tracks: Vec<Track> = (0..700)
        .map(|i| {
            let mut t = Track {
                observations: cameras
                    .iter()
                    .enumerate()
                    .map(|(camera, c)| Observation {
                        camera,
                        pixel: c.project(&point).unwrap(),
                    })
                    .collect(),
            };
            t.observations.truncate(2 + i % 3);
            for o in &mut t.observations {
                o.pixel += Vector2::new(
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                );
            }
            t
        })
        .collect();
    for method in [
        Method::Midpoint,
        Method::L2,
        Method::Uncertainty,
        Method::Dlt,
    ] {
        let uncertainty = BatchUncertainty::default();
        let through =
            triangulate_tracks_through_lenses(&pinholes, &tracks, &uncertainty, method, &options);
        let direct =
            triangulate_tracks_with_uncertainty(&cameras, &tracks, &uncertainty, method, &options);
        assert_eq!(through, direct, "{method}");
    }
}
