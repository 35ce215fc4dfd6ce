//! Oracles of `sfm::bundle_adjustment::adjust`: exact recovery of noise-free scenes from
//! perturbed starts (after a similarity alignment), the robust loss against the
//! adjustment of the inliers alone, scipy's `least_squares` on the same problems
//! (tests/fixtures/bundle-adjustment, written by scripts/ba_fixtures.py), the gauge, the
//! flag of points behind a camera and the rejection of bad input.

use nalgebra::{Matrix3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use trilab::geometry::alignment::umeyama;
use trilab::geometry::{Camera, CameraModel, LensCamera, Pose, rotation};
use trilab::sfm::bundle_adjustment::{
    Adjustment, BundleAdjustmentError, BundleAdjustmentOptions, BundleAdjustmentProblem,
    IntrinsicsRefinement, Loss, Observation, RefinedIntrinsics, Termination, adjust,
};

#[path = "common/ba_fixture.rs"]
mod ba_fixture;

/// `cameras` cameras on a ring of radius 6 about the origin looking at it, `points` points
/// in the cube `[-1.5, 1.5]^3`, every point seen by every camera; the cameras' lens models
/// are `models[j % models.len()]`.
struct Scene {
    cameras: Vec<LensCamera>,
    points: Vec<Vector3<f64>>,
}

fn scene(rng: &mut ChaCha8Rng, cameras: usize, points: usize, models: &[CameraModel]) -> Scene {
    let cameras = (0..cameras)
        .map(|j| {
            let angle = 2.0 * std::f64::consts::PI * j as f64 / cameras as f64
                + rng.random_range(-0.2..0.2);
            let center = Vector3::new(
                6.0 * angle.cos(),
                6.0 * angle.sin(),
                rng.random_range(-1.0..1.0),
            );
            let target = Vector3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                0.0,
            );
            let model = models[j % models.len()];
            let pinhole =
                Camera::look_at(*model.intrinsics(), center, target, Vector3::z()).unwrap();
            LensCamera::new(model, *pinhole.cam_from_world()).unwrap()
        })
        .collect();
    let points = (0..points)
        .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.5..1.5)))
        .collect();
    Scene { cameras, points }
}

fn observe(scene: &Scene, rng: &mut ChaCha8Rng, noise_px: f64) -> Vec<Observation> {
    let noise = Normal::new(0.0, noise_px.max(f64::MIN_POSITIVE)).unwrap();
    let mut observations = Vec::new();
    for (j, camera) in scene.cameras.iter().enumerate() {
        for (i, point) in scene.points.iter().enumerate() {
            let mut pixel = camera.project(point).unwrap();
            if noise_px > 0.0 {
                pixel += Vector2::new(noise.sample(rng), noise.sample(rng));
            }
            observations.push(Observation::new(j, i, pixel));
        }
    }
    observations
}

/// The cameras rotated by about `angle` rad, centres and points moved by about `shift`,
/// focal lengths scaled by about `1 + focal` and principal points moved by about `pp` px.
fn perturbed(
    scene: &Scene,
    rng: &mut ChaCha8Rng,
    angle: f64,
    shift: f64,
    focal: f64,
    pp: f64,
) -> (Vec<LensCamera>, Vec<Vector3<f64>>) {
    let mut gaussian = |sigma: f64| Normal::new(0.0, sigma).unwrap().sample(rng);
    let cameras = scene
        .cameras
        .iter()
        .map(|camera| {
            let pose = camera.pinhole().cam_from_world();
            let w = Vector3::new(gaussian(angle), gaussian(angle), gaussian(angle));
            let center = camera.pinhole().center()
                + Vector3::new(gaussian(shift), gaussian(shift), gaussian(shift));
            let model = camera.model();
            let mut params = model.params().to_vec();
            let single = model.id().param_names()[0] == "f";
            let focals = if single { 1 } else { 2 };
            for f in &mut params[..focals] {
                *f *= 1.0 + gaussian(focal.max(f64::MIN_POSITIVE));
            }
            for c in &mut params[focals..focals + 2] {
                *c += gaussian(pp.max(f64::MIN_POSITIVE));
            }
            let (width, height) = model.image_size().unwrap();
            let model = CameraModel::new(model.id(), &params, width, height).unwrap();
            LensCamera::new(
                model,
                Pose::from_center(rotation::exp(&w) * pose.rotation, center),
            )
            .unwrap()
        })
        .collect();
    let points = scene
        .points
        .iter()
        .map(|p| p + Vector3::new(gaussian(shift), gaussian(shift), gaussian(shift)))
        .collect();
    (cameras, points)
}

fn pinhole_model(f: f64) -> CameraModel {
    CameraModel::from_colmap("PINHOLE", &[f, f * 1.01, 322.0, 238.0], 640, 480).unwrap()
}

/// The adjusted scene mapped onto the truth by the similarity of the points (Umeyama);
/// returns the largest point and centre error relative to the scene's size (3) and the
/// largest rotation error in radians.
fn aligned_errors(adjusted: &Adjustment, truth: &Scene) -> (f64, f64, f64) {
    let similarity = umeyama(&adjusted.points_in_world, &truth.points, None).unwrap();
    let size = 3.0;
    let point_error = adjusted
        .points_in_world
        .iter()
        .zip(&truth.points)
        .map(|(p, t)| (similarity.apply(p) - t).norm() / size)
        .fold(0.0, f64::max);
    let mut center_error = 0.0f64;
    let mut rotation_error = 0.0f64;
    for (camera, true_camera) in adjusted.cameras.iter().zip(&truth.cameras) {
        let center = similarity.apply(camera.pinhole().center());
        center_error = center_error.max((center - true_camera.pinhole().center()).norm() / size);
        let rotation: Matrix3<f64> =
            camera.pinhole().cam_from_world().rotation * similarity.rotation.transpose();
        rotation_error = rotation_error.max(rotation::angle_between(
            &rotation,
            &true_camera.pinhole().cam_from_world().rotation,
        ));
    }
    (point_error, center_error, rotation_error)
}

/// Noise-free observations from a start off by about 0.02 rad and 2 % of the scene: the
/// adjustment reaches zero cost and the true cameras and points, to 1e-9 relative, once
/// the similarity left free by the data (the gauge is the start's) is taken out.
#[test]
fn noise_free_scenes_are_recovered_exactly_from_perturbed_starts() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let opencv = CameraModel::from_colmap(
        "OPENCV",
        &[780.0, 770.0, 318.0, 243.0, -0.12, 0.03, 0.0008, -0.0004],
        640,
        480,
    )
    .unwrap();
    let radial =
        CameraModel::from_colmap("SIMPLE_RADIAL", &[700.0, 320.0, 240.0, 0.05], 640, 480).unwrap();
    let cases = [
        (
            "pinhole, 3 cameras",
            vec![pinhole_model(800.0)],
            3,
            20,
            false,
        ),
        (
            "pinhole, 7 cameras",
            vec![pinhole_model(800.0), pinhole_model(650.0)],
            7,
            150,
            false,
        ),
        ("distorted, 5 cameras", vec![opencv, radial], 5, 80, false),
        (
            "intrinsics refined, 6 cameras",
            vec![pinhole_model(800.0), opencv, radial],
            6,
            120,
            true,
        ),
    ];
    for (name, models, cameras, points, refine) in cases {
        let truth = scene(&mut rng, cameras, points, &models);
        let observations = observe(&truth, &mut rng, 0.0);
        let (focal, pp) = if refine { (0.01, 2.0) } else { (0.0, 0.0) };
        let (start_cameras, start_points) = perturbed(&truth, &mut rng, 0.02, 0.06, focal, pp);
        let start_cameras = if refine {
            start_cameras
        } else {
            // Intrinsics fixed: the start keeps the true ones.
            start_cameras
                .iter()
                .zip(&truth.cameras)
                .map(|(c, t)| LensCamera::new(*t.model(), *c.pinhole().cam_from_world()).unwrap())
                .collect()
        };
        let problem = BundleAdjustmentProblem {
            cameras: start_cameras,
            points_in_world: start_points,
            observations,
        };
        let options = BundleAdjustmentOptions {
            refine_intrinsics: if refine {
                IntrinsicsRefinement::All(RefinedIntrinsics::ALL)
            } else {
                IntrinsicsRefinement::Fixed
            },
            ..Default::default()
        };
        let adjusted = adjust(&problem, &options).unwrap();
        let report = adjusted.report;
        assert!(report.initial_cost > 1e3, "{name}: {report:?}");
        assert!(
            report.termination != Termination::MaxIterations
                && report.termination != Termination::NoProgress,
            "{name}: {report:?}"
        );
        // Rounding in the pixels (1e-13 relative of ~500 px) bounds the cost from below.
        let floor = problem.observations.len() as f64 * 1e-18;
        assert!(report.final_cost <= floor, "{name}: {report:?}");
        let (point_error, center_error, rotation_error) = aligned_errors(&adjusted, &truth);
        assert!(
            point_error <= 1e-9 && center_error <= 1e-9 && rotation_error <= 1e-9,
            "{name}: points {point_error:e}, centres {center_error:e}, rotations {rotation_error:e} ({report:?})"
        );
        for (camera, true_camera) in adjusted.cameras.iter().zip(&truth.cameras) {
            let (k, t) = (
                camera.model().intrinsics(),
                true_camera.model().intrinsics(),
            );
            let error = [(k.fx, t.fx), (k.fy, t.fy), (k.cx, t.cx), (k.cy, t.cy)]
                .iter()
                .map(|(a, b)| (a - b).abs() / b)
                .fold(0.0, f64::max);
            assert!(error <= 1e-9, "{name}: intrinsics {k:?} vs {t:?}");
            let distortion = if camera.model().id().param_names()[0] == "f" {
                3
            } else {
                4
            };
            assert_eq!(
                camera.model().params()[distortion..],
                true_camera.model().params()[distortion..]
            );
        }
        assert!(adjusted.points_behind_camera.is_empty(), "{name}");
        println!(
            "{name}: {report:?}, errors {point_error:.1e} {center_error:.1e} {rotation_error:.1e}"
        );
    }
}

/// Camera 0's pose and the distance between the centres of cameras 0 and 1 are those of the
/// start, to rounding, whatever the noise.
#[test]
fn the_gauge_is_camera_zero_and_the_first_baseline() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let truth = scene(&mut rng, 4, 60, &[pinhole_model(700.0)]);
    let observations = observe(&truth, &mut rng, 1.0);
    let (cameras, points) = perturbed(&truth, &mut rng, 0.01, 0.05, 0.0, 0.0);
    let problem = BundleAdjustmentProblem {
        cameras,
        points_in_world: points,
        observations,
    };
    let adjusted = adjust(&problem, &BundleAdjustmentOptions::default()).unwrap();
    assert!(
        matches!(
            adjusted.report.termination,
            Termination::ConvergedCost
                | Termination::ConvergedStep
                | Termination::ConvergedGradient
        ),
        "{:?}",
        adjusted.report
    );
    let (before, after) = (&problem.cameras, &adjusted.cameras);
    let pose = |c: &LensCamera| *c.pinhole().cam_from_world();
    assert_eq!(pose(&before[0]), pose(&after[0]));
    let baseline = |c: &[LensCamera]| (c[1].pinhole().center() - c[0].pinhole().center()).norm();
    assert!((baseline(before) - baseline(after)).abs() < 1e-13 * baseline(before));
    assert!((before[1].pinhole().center() - after[1].pinhole().center()).norm() > 1e-4);
    assert!(adjusted.report.final_cost < adjusted.report.initial_cost);
}

/// With 20 % gross outliers, the Cauchy adjustment of all observations leaves the inliers'
/// errors where the Cauchy adjustment of the inliers alone puts them.
///
/// # Tolerance
/// To first order an observation with error `r` pulls the estimate as an ordinary
/// observation whose error is the loss's influence `psi(r) = rho'(|r|^2) r =
/// c^2 r / (c^2 + |r|^2)`, of norm at most `c^2 / |r| <= c^2 / r_min` for an outlier at least
/// `r_min` off. Through its point, such an observation moves each other error of the same
/// point by at most `|psi|` times its leverage, which is below 1; through its camera, the
/// pull is shared by the camera's hundred observations and smaller. With at most `k`
/// outliers on one point, each inlier error moves by at most `k c^2 / r_min`:
/// here `k = 2`, `c = 1.5 px`, `r_min = 30 px`, so 0.15 px, a third of the pixel noise
/// (0.5 px). Least squares on the same data moves the inliers by several pixels: the test
/// tells a robust adjustment from a plain one.
#[test]
fn cauchy_with_outliers_matches_the_adjustment_of_the_inliers_alone() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (cameras, points) = (10, 100);
    let truth = scene(
        &mut rng,
        cameras,
        points,
        &[pinhole_model(800.0), pinhole_model(700.0)],
    );
    let mut observations = observe(&truth, &mut rng, 0.5);
    let (scale, r_min, per_point) = (1.5, 30.0, 2);
    let mut outlier = vec![false; observations.len()];
    for point in 0..points {
        // Two distinct cameras of ten: 20 % of the observations.
        let first = rng.random_range(0..cameras);
        let second = (first + rng.random_range(1..cameras)) % cameras;
        for camera in [first, second] {
            let index = camera * points + point;
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let magnitude = rng.random_range(r_min..2.0 * r_min);
            observations[index].pixel += Vector2::new(angle.cos(), angle.sin()) * magnitude;
            outlier[index] = true;
        }
    }
    let (start_cameras, start_points) = perturbed(&truth, &mut rng, 0.005, 0.02, 0.0, 0.0);
    let all = BundleAdjustmentProblem {
        cameras: start_cameras.clone(),
        points_in_world: start_points.clone(),
        observations: observations.clone(),
    };
    let inliers = BundleAdjustmentProblem {
        cameras: start_cameras,
        points_in_world: start_points,
        observations: observations
            .iter()
            .zip(&outlier)
            .filter(|(_, o)| !**o)
            .map(|(o, _)| *o)
            .collect(),
    };
    let cauchy = BundleAdjustmentOptions {
        loss: Loss::Cauchy,
        loss_scale_px: scale,
        ..Default::default()
    };
    let errors = |adjusted: &Adjustment| -> Vec<Vector2<f64>> {
        inliers
            .observations
            .iter()
            .map(|o| {
                adjusted.cameras[o.camera]
                    .project(&adjusted.points_in_world[o.point])
                    .unwrap()
                    - o.pixel
            })
            .collect()
    };
    let reference = adjust(&inliers, &cauchy).unwrap();
    let robust = adjust(&all, &cauchy).unwrap();
    let plain = adjust(&all, &BundleAdjustmentOptions::default()).unwrap();
    for adjusted in [&reference, &robust, &plain] {
        assert!(
            matches!(
                adjusted.report.termination,
                Termination::ConvergedCost
                    | Termination::ConvergedStep
                    | Termination::ConvergedGradient
            ),
            "{:?}",
            adjusted.report
        );
    }
    let tolerance = per_point as f64 * scale * scale / r_min;
    let largest_change = |adjusted: &Adjustment| {
        errors(adjusted)
            .iter()
            .zip(errors(&reference))
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let (robust_change, plain_change) = (largest_change(&robust), largest_change(&plain));
    println!(
        "inlier errors moved by at most {robust_change:.4} px (Cauchy), {plain_change:.3} px (least squares); tolerance {tolerance} px"
    );
    assert!(
        robust_change <= tolerance,
        "{robust_change} px > {tolerance} px"
    );
    assert!(
        plain_change > 3.0 * tolerance,
        "least squares moved the inliers by only {plain_change} px"
    );
}

/// A point reconstructed behind both cameras that see it, with observations consistent
/// with it, stays there at zero cost and is reported, not dropped.
#[test]
fn points_behind_a_camera_are_flagged() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let truth = scene(&mut rng, 3, 30, &[pinhole_model(800.0)]);
    let mut observations = observe(&truth, &mut rng, 0.0);
    let mut points = truth.points.clone();
    // Behind every camera: on the far side of camera 0's centre, seen by it only through
    // the pinhole's mirror image.
    let c0 = *truth.cameras[0].pinhole().center();
    let behind = c0 + (c0 - truth.points[4]) * 0.5;
    points[4] = behind;
    for o in observations.iter_mut().filter(|o| o.point == 4) {
        let k = truth.cameras[o.camera].model().intrinsics();
        let p = truth.cameras[o.camera].pinhole().point_in_cam(&behind);
        o.pixel = k.project(&p);
    }
    let problem = BundleAdjustmentProblem {
        cameras: truth.cameras.clone(),
        points_in_world: points,
        observations,
    };
    let adjusted = adjust(&problem, &BundleAdjustmentOptions::default()).unwrap();
    assert_eq!(adjusted.points_behind_camera, vec![4]);
    assert!((adjusted.points_in_world[4] - behind).norm() < 1e-9);
    assert!(adjusted.report.final_cost < 1e-15, "{:?}", adjusted.report);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let truth = scene(&mut rng, 3, 10, &[pinhole_model(800.0)]);
    let observations = observe(&truth, &mut rng, 0.5);
    let good = BundleAdjustmentProblem {
        cameras: truth.cameras.clone(),
        points_in_world: truth.points.clone(),
        observations,
    };
    let options = BundleAdjustmentOptions::default();
    adjust(&good, &options).unwrap();
    let mut nan_point = good.clone();
    nan_point.points_in_world[2].y = f64::NAN;
    let mut nan_pixel = good.clone();
    nan_pixel.observations[5].pixel.x = f64::INFINITY;
    let mut unknown_camera = good.clone();
    unknown_camera.observations[0].camera = 3;
    let mut unknown_point = good.clone();
    unknown_point.observations[0].point = 10;
    let mut one_camera = good.clone();
    one_camera.cameras.truncate(1);
    let mut lonely = good.clone();
    lonely
        .observations
        .retain(|o| o.point != 7 || o.camera == 0);
    let mut coincident = good.clone();
    coincident.cameras[1] = LensCamera::new(
        *coincident.cameras[1].model(),
        Pose::from_center(
            coincident.cameras[1].pinhole().cam_from_world().rotation,
            *coincident.cameras[0].pinhole().center(),
        ),
    )
    .unwrap();
    let cases = [
        (nan_point, "points[2]: not a finite position"),
        (nan_pixel, "observations[5]: pixel is not finite"),
        (
            unknown_camera,
            "observations[0]: camera index 3 out of range (there are 3 cameras)",
        ),
        (
            unknown_point,
            "observations[0]: point index 10 out of range (there are 10 points)",
        ),
        (
            one_camera,
            "bundle adjustment needs at least 2 cameras, got 1",
        ),
        (lonely, "points[7]: needs at least 2 observations, got 1"),
        (
            coincident,
            "cameras[0] and cameras[1] share their centre: the scale gauge (their distance) is undefined",
        ),
    ];
    for (problem, message) in cases {
        let error = adjust(&problem, &options).unwrap_err();
        assert_eq!(error.to_string(), message);
    }
    let per_camera = BundleAdjustmentOptions {
        refine_intrinsics: IntrinsicsRefinement::PerCamera(vec![RefinedIntrinsics::ALL]),
        ..Default::default()
    };
    assert!(matches!(
        adjust(&good, &per_camera),
        Err(BundleAdjustmentError::IntrinsicsRefinementCount { got: 1, cameras: 3 })
    ));
    let bad_scale = BundleAdjustmentOptions {
        loss_scale_px: f64::NAN,
        ..Default::default()
    };
    assert_eq!(
        adjust(&good, &bad_scale).unwrap_err().to_string(),
        "options.loss_scale_px: must be a positive number of pixels"
    );
}

/// scipy's `least_squares` (trust-region reflective, sparse Jacobian, tolerances 1e-15) on
/// the same problems from the same start and on the same gauge: trilab's start costs agree
/// to 1e-12 (the same model) and its final cost is within 1e-8 relative of scipy's, either
/// side.
#[test]
fn final_costs_match_scipy_least_squares() {
    let problems = ba_fixture::problems();
    assert_eq!(problems.len(), 5);
    for p in &problems {
        let report = adjust(&p.problem(None), &p.options()).unwrap().report;
        ba_fixture::assert_matches(
            "scipy",
            &p.name,
            &report,
            (p.initial_cost, p.final_cost),
            1e-8,
        );
    }
}

/// A pinhole camera through [`BundleAdjustmentProblem::from_pinhole`] adjusts like its
/// COLMAP PINHOLE model.
#[test]
fn pinhole_cameras_and_their_models_adjust_alike() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let truth = scene(&mut rng, 3, 25, &[pinhole_model(750.0)]);
    let observations = observe(&truth, &mut rng, 0.7);
    let (cameras, points) = perturbed(&truth, &mut rng, 0.01, 0.03, 0.0, 0.0);
    let pinholes: Vec<Camera> = cameras
        .iter()
        .map(|c| Camera::new(*c.model().intrinsics(), *c.pinhole().cam_from_world()).unwrap())
        .collect();
    let as_models = BundleAdjustmentProblem {
        cameras,
        points_in_world: points.clone(),
        observations: observations.clone(),
    };
    let as_pinholes = BundleAdjustmentProblem::from_pinhole(&pinholes, points, observations);
    let options = BundleAdjustmentOptions::default();
    let (a, b) = (
        adjust(&as_models, &options).unwrap(),
        adjust(&as_pinholes, &options).unwrap(),
    );
    assert_eq!(a.report, b.report);
    assert_eq!(a.points_in_world, b.points_in_world);
}
