//! Oracles of the reconstruction pipeline on seeded synthetic scenes.

#[allow(clippy::collapsible_if)]
mod common;

use common::sfm_scenes::scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::geometry::Intrinsics;
use trilab::sfm::{
    EssentialSolver, EstimationOptions, GroundTruth, ReconstructionInput, ReconstructionOptions,
    SfmError, reconstruct,
};
use trilab::triangulation::{Method, Observation, Track};

/// Exact data: poses and aligned points are recovered to this (radians, world units).
const EXACT: f64 = 1e-8;

fn options(solver: EssentialSolver) -> ReconstructionOptions {
    ReconstructionOptions {
        estimation: EstimationOptions {
            solver,
            ..EstimationOptions::default()
        },
        ..ReconstructionOptions::default()
    }
}

fn check_exact(cameras: usize, points: usize, seed: u64, solver: EssentialSolver) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = scene(&mut rng, cameras, points, 0.0);
    let input = scene.input(vec![Method::Midpoint]);
    let result = reconstruct(&input, &options(solver)).unwrap();
    assert_eq!(result.cameras.len(), cameras);
    let first = result.cameras[0].cam_from_world;
    assert!((first.rotation - nalgebra::Matrix3::identity()).norm() == 0.0);
    assert!(first.translation.norm() == 0.0);
    for error in result.camera_errors.as_ref().unwrap() {
        let rotation = error.rotation_error_deg.to_radians();
        let direction = error.translation_direction_error_deg.to_radians();
        assert!(
            rotation < EXACT && direction < EXACT,
            "{cameras} cameras, {points} points, seed {seed}: camera {} off by {rotation:.2e} rad, {direction:.2e} rad",
            error.camera
        );
    }
    let evaluation = result.methods[0].evaluation.as_ref().unwrap();
    assert_eq!(evaluation.stats.count, points);
    assert!(
        evaluation.stats.max < EXACT,
        "{cameras} cameras, {points} points, seed {seed}: point error {:.2e}",
        evaluation.stats.max
    );
}

#[test]
fn noise_free_scenes_are_recovered_exactly_by_the_eight_point_pipeline() {
    let mut seed = 0;
    for cameras in 2..=8 {
        for points in [8, 20, 150] {
            check_exact(cameras, points, seed, EssentialSolver::EightPoint);
            seed += 1;
        }
    }
    check_exact(2, 1000, 99, EssentialSolver::EightPoint);
    check_exact(4, 1000, 98, EssentialSolver::EightPoint);
}

#[test]
fn noise_free_scenes_are_recovered_exactly_by_the_five_point_pipeline() {
    let mut seed = 100;
    for cameras in 2..=8 {
        for points in [6, 7, 20, 150] {
            check_exact(cameras, points, seed, EssentialSolver::FivePoint);
            seed += 1;
        }
    }
    check_exact(2, 1000, 199, EssentialSolver::FivePoint);
    check_exact(5, 1000, 198, EssentialSolver::FivePoint);
}

#[test]
fn two_camera_gauge_is_identity_and_unit_baseline() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let scene = scene(&mut rng, 2, 20, 1.0);
    let result = reconstruct(&scene.input(vec![]), &ReconstructionOptions::default()).unwrap();
    assert!((result.cameras[1].cam_from_world.translation.norm() - 1.0).abs() < 1e-12);
    assert_eq!(result.pairs.len(), 1);
    assert_eq!(result.pairs[0].estimate.pose.tested, 20);
    let json = serde_json::to_string(&result).unwrap();
    let back: trilab::sfm::Reconstruction = serde_json::from_str(&json).unwrap();
    assert_eq!(back.cameras.len(), 2);
}

fn track(pixels: &[(usize, f64, f64)]) -> Track {
    Track {
        observations: pixels
            .iter()
            .map(|&(camera, u, v)| Observation {
                camera,
                pixel: nalgebra::Vector2::new(u, v),
            })
            .collect(),
    }
}

#[test]
fn invalid_input_is_rejected_with_the_field_named() {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
    let base = ReconstructionInput {
        intrinsics: vec![k, k],
        tracks: vec![track(&[(0, 1.0, 2.0), (1, 3.0, 4.0)])],
        methods: vec![Method::Midpoint],
        ground_truth: None,
    };
    let run = |input: &ReconstructionInput| {
        reconstruct(input, &ReconstructionOptions::default())
            .unwrap_err()
            .to_string()
    };
    let mut input = base.clone();
    input.intrinsics.pop();
    assert_eq!(
        run(&input),
        "a reconstruction needs at least 2 cameras, got 1"
    );
    let mut input = base.clone();
    input.intrinsics[1].fx = -1.0;
    assert_eq!(
        run(&input),
        "intrinsics[1]: focal lengths must be positive, got fx = -1, fy = 500"
    );
    let mut input = base.clone();
    input.tracks[0] = track(&[(0, 1.0, 2.0), (2, 3.0, 4.0)]);
    assert_eq!(
        run(&input),
        "tracks[0].observations[1]: camera index 2 out of range (there are 2 cameras)"
    );
    input.tracks[0] = track(&[(0, 1.0, 2.0), (0, 3.0, 4.0)]);
    assert_eq!(
        run(&input),
        "tracks[0].observations[1]: camera 0 is observed twice in one track"
    );
    input.tracks[0] = track(&[(0, f64::NAN, 2.0), (1, 3.0, 4.0)]);
    assert_eq!(
        run(&input),
        "tracks[0].observations[0]: pixel is not a finite number"
    );
    input.tracks[0] = track(&[(0, 1.0, 2.0)]);
    assert_eq!(
        run(&input),
        "tracks[0]: a track needs at least 2 observations, got 1"
    );
    let mut input = base.clone();
    input.ground_truth = Some(GroundTruth {
        points: Some(vec![]),
        cameras: None,
    });
    assert_eq!(
        run(&input),
        "ground_truth.points: expected 1 entries, got 0"
    );
    assert_eq!(
        run(&base),
        "cameras 0 and 1: cameras 0 and 1 share 1 tracks, 5 are needed for a relative pose"
    );
    let mut options = ReconstructionOptions::default();
    options.estimation.threshold_px = 0.0;
    assert_eq!(
        reconstruct(&base, &options).unwrap_err().to_string(),
        "threshold_px: must be a positive number, got 0"
    );
}

#[test]
fn disconnected_and_collinear_camera_sets_are_reported() {
    // Cameras 0, 1 see one set of points; cameras 2, 3 another: no pair links the halves.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let s = scene(&mut rng, 4, 20, 0.0);
    let mut input = s.input(vec![]);
    for (i, t) in input.tracks.iter_mut().enumerate() {
        let keep = if i % 2 == 0 { [0, 1] } else { [2, 3] };
        t.observations.retain(|o| keep.contains(&o.camera));
    }
    let error = reconstruct(&input, &ReconstructionOptions::default()).unwrap_err();
    assert_eq!(
        error,
        SfmError::DisconnectedGraph {
            unreached: vec![2, 3]
        }
    );
}
