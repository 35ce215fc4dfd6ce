//! Oracles of the two-view estimators, the averaging steps and the similarity alignment.

#[allow(clippy::collapsible_if)]
mod common;

use common::sfm_scenes::{random_unit, scene};
use nalgebra::{Matrix3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::alignment::{Similarity, umeyama};
use trilab::geometry::rotation::{self, angle_between};
use trilab::sfm::{
    Correspondences, EstimationOptions, RansacOptions, RelativeRotation, RotationAveraging,
    average_rotations, estimate_two_view, five_point,
};

/// `det E` and `|2 E E^T E - tr(E E^T) E|` of a unit-norm E.
fn essential_residuals(e: &Matrix3<f64>) -> (f64, f64) {
    let e = e / e.norm();
    let eet = e * e.transpose();
    (
        e.determinant().abs(),
        (2.0 * eet * e - e * eet.trace()).norm(),
    )
}

fn pair(seed: u64, points: usize, sigma: f64) -> (Correspondences, Matrix3<f64>, Vector3<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let s = scene(&mut rng, 2, points, sigma);
    let (p0, p1) = s.pair_pixels(0, 1);
    let (c0, c1) = (s.cameras[0].cam_from_world(), s.cameras[1].cam_from_world());
    let r01 = c1.rotation * c0.rotation.transpose();
    let t01 = c1.translation - r01 * c0.translation;
    let k = [*s.cameras[0].intrinsics(), *s.cameras[1].intrinsics()];
    (
        Correspondences::new(k, p0, p1).unwrap(),
        r01,
        t01.normalize(),
    )
}

#[test]
fn every_five_point_solution_is_essential_and_the_true_e_is_among_the_minimal_ones() {
    let mut worst_truth: f64 = 0.0;
    for seed in 0..300 {
        let (corr, r01, t01) = pair(seed, 5, 0.0);
        let truth = rotation::skew(&t01) * r01;
        let truth = truth / truth.norm();
        let [x0, x1] = &corr.normalized;
        let solutions = five_point(x0, x1).unwrap();
        assert!(solutions.len() <= 10);
        for e in &solutions {
            let (det, trace) = essential_residuals(e);
            assert!(
                det < 1e-10 && trace < 1e-10,
                "seed {seed}: {det:.1e} {trace:.1e}"
            );
        }
        let nearest = solutions
            .iter()
            .map(|e| (e - truth).norm().min((e + truth).norm()))
            .fold(f64::INFINITY, f64::min);
        if nearest > 1e-9 {
            println!("seed {seed}: true E missed by {nearest:.2e}");
        }
        worst_truth = worst_truth.max(nearest);
    }
    assert!(worst_truth < 1e-8, "true E missed by {worst_truth:.2e}");
}

#[test]
fn non_minimal_solutions_are_essential_on_noisy_data() {
    for seed in 0..100 {
        let points = 6 + (seed as usize % 60);
        let (corr, _, _) = pair(1000 + seed, points, 1.0);
        let [x0, x1] = &corr.normalized;
        let solutions = five_point(x0, x1).unwrap();
        assert!(!solutions.is_empty(), "seed {seed}");
        for e in &solutions {
            let (det, trace) = essential_residuals(e);
            assert!(
                det < 1e-10 && trace < 1e-10,
                "seed {seed}: {det:.1e} {trace:.1e}"
            );
        }
    }
}

#[test]
fn msac_finds_the_inliers_among_30_percent_outliers() {
    let options = EstimationOptions {
        // 3 sigma of the 1 px noise.
        threshold_px: 3.0,
        ransac: Some(RansacOptions::default()),
        ..EstimationOptions::default()
    };
    for seed in 0..10 {
        let mut rng = ChaCha8Rng::seed_from_u64(500 + seed);
        let s = scene(&mut rng, 2, 200, 1.0);
        let (p0, mut p1) = s.pair_pixels(0, 1);
        let mut outlier = vec![false; p1.len()];
        for i in 0..p1.len() {
            if rng.random::<f64>() < 0.3 {
                outlier[i] = true;
                p1[i] = Vector2::new(rng.random_range(0.0..640.0), rng.random_range(0.0..480.0));
            }
        }
        let k = [*s.cameras[0].intrinsics(), *s.cameras[1].intrinsics()];
        let corr = Correspondences::new(k, p0, p1).unwrap();
        let estimate = estimate_two_view(&corr, &options, &mut rng).unwrap();
        let true_inliers = outlier.iter().filter(|o| !**o).count();
        let found = estimate.inlier_count;
        let correct = (0..outlier.len())
            .filter(|&i| estimate.inliers[i] && !outlier[i])
            .count();
        let recall = correct as f64 / true_inliers as f64;
        let precision = correct as f64 / found as f64;
        assert!(
            recall >= 0.95 && precision >= 0.95,
            "seed {seed}: recall {recall:.3}, precision {precision:.3}"
        );
        assert!(estimate.iterations < RansacOptions::default().max_iterations);
    }
}

fn random_rotations(rng: &mut ChaCha8Rng, n: usize) -> Vec<Matrix3<f64>> {
    (0..n)
        .map(|_| rotation::exp(&(random_unit(rng) * rng.random_range(0.0..3.0))))
        .collect()
}

fn perturb(rng: &mut ChaCha8Rng, r: &Matrix3<f64>, sigma_rad: f64) -> Matrix3<f64> {
    let angle: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng);
    rotation::from_axis_angle(&random_unit(rng), angle * sigma_rad) * r
}

/// Spanning-tree solution: R_j = R_ij R_i along the edges from camera 0, first edge wins.
fn spanning_tree(n: usize, edges: &[RelativeRotation]) -> Vec<Matrix3<f64>> {
    let mut rotations: Vec<Option<Matrix3<f64>>> = vec![None; n];
    rotations[0] = Some(Matrix3::identity());
    for _ in 0..n {
        for e in edges {
            match (rotations[e.first], rotations[e.second]) {
                (Some(ri), None) => rotations[e.second] = Some(e.rotation * ri),
                (None, Some(rj)) => rotations[e.first] = Some(e.rotation.transpose() * rj),
                _ => {}
            }
        }
    }
    rotations.into_iter().map(Option::unwrap).collect()
}

/// Gauge-free error: mean angle of the relative rotations over all camera pairs, radians.
fn relative_error(found: &[Matrix3<f64>], truth: &[Matrix3<f64>]) -> f64 {
    let n = found.len();
    let mut sum = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            sum += angle_between(
                &(found[j] * found[i].transpose()),
                &(truth[j] * truth[i].transpose()),
            );
        }
    }
    sum / (n * (n - 1) / 2) as f64
}

#[test]
fn rotation_averaging_is_exact_on_consistent_graphs_and_beats_the_spanning_tree_under_noise() {
    let (mut l2_total, mut l1_total, mut tree_total) = (0.0, 0.0, 0.0);
    let trials = 60;
    for seed in 0..trials {
        let mut rng = ChaCha8Rng::seed_from_u64(700 + seed);
        let n = rng.random_range(3..10);
        let truth = random_rotations(&mut rng, n);
        let mut exact = Vec::new();
        let mut noisy = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if j == i + 1 || rng.random::<f64>() < 0.6 {
                    let rotation = truth[j] * truth[i].transpose();
                    exact.push(RelativeRotation {
                        first: i,
                        second: j,
                        rotation,
                    });
                    noisy.push(RelativeRotation {
                        first: i,
                        second: j,
                        rotation: perturb(&mut rng, &rotation, 1f64.to_radians()),
                    });
                }
            }
        }
        for method in [RotationAveraging::ChordalL2, RotationAveraging::RobustL1] {
            let found = average_rotations(n, &exact, method).unwrap();
            assert!(
                relative_error(&found, &truth) < 1e-12,
                "seed {seed} {method:?}"
            );
        }
        let l2 = average_rotations(n, &noisy, RotationAveraging::ChordalL2).unwrap();
        let l1 = average_rotations(n, &noisy, RotationAveraging::RobustL1).unwrap();
        l2_total += relative_error(&l2, &truth);
        l1_total += relative_error(&l1, &truth);
        tree_total += relative_error(&spanning_tree(n, &noisy), &truth);
    }
    let (l2, l1, tree) = (
        (l2_total / trials as f64).to_degrees(),
        (l1_total / trials as f64).to_degrees(),
        (tree_total / trials as f64).to_degrees(),
    );
    println!(
        "mean relative rotation error, deg: chordal l2 {l2:.4}, l1 irls {l1:.4}, spanning tree {tree:.4}"
    );
    assert!(l2 <= tree && l1 <= tree, "l2 {l2}, l1 {l1}, tree {tree}");
}

#[test]
fn robust_rotation_averaging_resists_a_corrupted_edge() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let n = 6;
    let truth = random_rotations(&mut rng, n);
    let mut edges = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let rotation = truth[j] * truth[i].transpose();
            edges.push(RelativeRotation {
                first: i,
                second: j,
                rotation: perturb(&mut rng, &rotation, 0.2f64.to_radians()),
            });
        }
    }
    edges[3].rotation = rotation::from_axis_angle(&Vector3::x(), 2.0) * edges[3].rotation;
    let l2 = relative_error(
        &average_rotations(n, &edges, RotationAveraging::ChordalL2).unwrap(),
        &truth,
    );
    let l1 = relative_error(
        &average_rotations(n, &edges, RotationAveraging::RobustL1).unwrap(),
        &truth,
    );
    assert!(l1 < 0.5 * l2, "l1 {l1}, l2 {l2}");
}

#[test]
fn umeyama_recovers_random_similarities() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let truth = Similarity {
            scale: 10f64.powf(rng.random_range(-2.0..2.0)),
            rotation: rotation::exp(&(random_unit(&mut rng) * rng.random_range(0.0..3.1))),
            translation: random_unit(&mut rng) * rng.random_range(0.0..100.0),
        };
        let n = rng.random_range(3..50);
        let source: Vec<Vector3<f64>> = (0..n)
            .map(|_| random_unit(&mut rng) * rng.random_range(0.1..5.0))
            .collect();
        let target: Vec<Vector3<f64>> = source.iter().map(|p| truth.apply(p)).collect();
        let found = umeyama(&source, &target, None).unwrap();
        assert!((found.scale / truth.scale - 1.0).abs() < 1e-10);
        assert!(angle_between(&found.rotation, &truth.rotation) < 1e-10);
        assert!(
            (found.translation - truth.translation).norm()
                < 1e-9 * (1.0 + truth.translation.norm())
        );
    }
}
