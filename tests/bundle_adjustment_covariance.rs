//! The first-order point covariances after bundle adjustment against Monte Carlo: the 95 %
//! ellipsoid of each adjusted point covers the true point in 95 % of noisy scenes, in the
//! adjustment's gauge (camera 0 and the distance of cameras 0 and 1 held at the truth).

use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use trilab::geometry::{Camera, Intrinsics};
use trilab::sfm::bundle_adjustment::{
    BundleAdjustmentError, BundleAdjustmentOptions, BundleAdjustmentProblem, Observation, adjust,
    point_covariances,
};

/// The 0.95 quantile of the chi-squared distribution with 3 degrees of freedom.
const CHI2_3_95: f64 = 7.814_727_903_251_178;

/// Three cameras on an arc of radius 6 looking at the origin, 10 points in `[-1, 1]^3`.
fn scene(rng: &mut ChaCha8Rng) -> (Vec<Camera>, Vec<Vector3<f64>>) {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
    let cameras = [-0.5f64, 0.1, 0.6]
        .iter()
        .map(|angle| {
            let center = Vector3::new(6.0 * angle.sin(), 0.5 * angle, -6.0 * angle.cos());
            Camera::look_at(k, center, Vector3::zeros(), -Vector3::y()).unwrap()
        })
        .collect();
    let points = (0..10)
        .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)))
        .collect();
    (cameras, points)
}

fn observe(
    cameras: &[Camera],
    points: &[Vector3<f64>],
    rng: &mut ChaCha8Rng,
    sigma: f64,
) -> Vec<Observation> {
    let noise = Normal::new(0.0, sigma).unwrap();
    let mut observations = Vec::new();
    for (j, camera) in cameras.iter().enumerate() {
        for (i, point) in points.iter().enumerate() {
            let pixel =
                camera.project(point).unwrap() + Vector2::new(noise.sample(rng), noise.sample(rng));
            observations.push(Observation::new(j, i, pixel));
        }
    }
    observations
}

#[test]
fn the_95_percent_ellipsoids_cover_the_true_points_in_93_to_97_percent_of_1000_scenes() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (cameras, points) = scene(&mut rng);
    let options = BundleAdjustmentOptions::default();
    let trials = 1000;
    let mut covered = 0;
    let mut estimated_sigmas = Vec::new();
    for trial in 0..trials {
        let observations = observe(&cameras, &points, &mut rng, 1.0);
        let problem = BundleAdjustmentProblem::from_pinhole(&cameras, points.clone(), observations);
        let adjusted = adjust(&problem, &options).unwrap();
        let covariances = point_covariances(&problem, &adjusted, &options, Some(1.0)).unwrap();
        assert_eq!(covariances.pixel_sigma_px, 1.0);
        // One point per scene, so that the trials are independent.
        let p = trial % points.len();
        let error = adjusted.points_in_world[p] - points[p];
        let inverse = covariances.covariances[p].try_inverse().unwrap();
        if (error.transpose() * inverse * error)[(0, 0)] <= CHI2_3_95 {
            covered += 1;
        }
        if trial < 100 {
            let estimated = point_covariances(&problem, &adjusted, &options, None).unwrap();
            estimated_sigmas.push(estimated.pixel_sigma_px);
        }
    }
    let coverage = covered as f64 / trials as f64;
    assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
    // The residual estimate of the pixel noise is near the true 1 px on average.
    let mean = estimated_sigmas.iter().sum::<f64>() / estimated_sigmas.len() as f64;
    assert!((0.9..1.1).contains(&mean), "estimated sigma {mean}");
}

#[test]
fn covariances_grow_with_the_noise_and_bad_sigmas_are_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (cameras, points) = scene(&mut rng);
    let options = BundleAdjustmentOptions::default();
    let observations = observe(&cameras, &points, &mut rng, 0.5);
    let problem = BundleAdjustmentProblem::from_pinhole(&cameras, points.clone(), observations);
    let adjusted = adjust(&problem, &options).unwrap();
    let one = point_covariances(&problem, &adjusted, &options, Some(1.0)).unwrap();
    let two = point_covariances(&problem, &adjusted, &options, Some(2.0)).unwrap();
    for (a, b) in one.covariances.iter().zip(&two.covariances) {
        assert!((b - a * 4.0).norm() <= 1e-12 * b.norm(), "{a} {b}");
        assert!(a.symmetric_eigenvalues().min() > 0.0, "{a}");
    }
    for sigma in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            point_covariances(&problem, &adjusted, &options, Some(sigma)),
            Err(BundleAdjustmentError::InvalidOption {
                field: "pixel_sigma_px",
                ..
            })
        ));
    }
    // Two cameras and one point: 4 residuals, 5 + 3 parameters.
    let tiny = BundleAdjustmentProblem::from_pinhole(
        &cameras[..2],
        vec![points[0]],
        vec![
            Observation::new(0, 0, cameras[0].project(&points[0]).unwrap()),
            Observation::new(1, 0, cameras[1].project(&points[0]).unwrap()),
        ],
    );
    let adjusted = adjust(&tiny, &options).unwrap();
    assert!(matches!(
        point_covariances(&tiny, &adjusted, &options, None),
        Err(BundleAdjustmentError::TooFewResiduals {
            residuals: 4,
            parameters: 8
        })
    ));
}
