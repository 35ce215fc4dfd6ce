//! `sfm::bundle_adjustment::adjust` against pycolmap's bundle adjuster (Ceres
//! Levenberg-Marquardt) on the problems of tests/fixtures/bundle-adjustment/problems.json,
//! from the same start: pycolmap.json, written by scripts/ba_pycolmap_fixtures.py, holds
//! pycolmap's final cost of each problem in trilab's units (`sum rho(|e|^2)`, recomputed
//! from pycolmap's refined reconstruction) and the rotations it started from.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Deserialize;
use trilab::geometry::{CameraModel, LensCamera, Pose};
use trilab::sfm::bundle_adjustment::{
    BundleAdjustmentOptions, BundleAdjustmentProblem, IntrinsicsRefinement, Loss, Observation,
    RefinedIntrinsics, Termination, adjust,
};

const PROBLEMS: &str = "tests/fixtures/bundle-adjustment/problems.json";
const PYCOLMAP: &str = "tests/fixtures/bundle-adjustment/pycolmap.json";

#[derive(Deserialize)]
struct Problems {
    problems: Vec<Problem>,
}

#[derive(Deserialize)]
struct Camera {
    params: [f64; 4],
    translation: [f64; 3],
}

#[derive(Deserialize)]
struct Problem {
    name: String,
    width: u64,
    height: u64,
    cameras: Vec<Camera>,
    points: Vec<[f64; 3]>,
    observations: Vec<(usize, usize, f64, f64)>,
    loss: Loss,
    loss_scale_px: f64,
    refine_intrinsics: bool,
}

#[derive(Deserialize)]
struct Reference {
    pycolmap: String,
    problems: Vec<Solved>,
}

/// pycolmap's result on one problem, or why the problem was left out.
#[derive(Deserialize)]
#[serde(untagged)]
enum Solved {
    Adjusted(Adjusted),
    Skipped { name: String, skipped: String },
}

#[derive(Deserialize)]
struct Adjusted {
    name: String,
    /// COLMAP's start rotations: the file's rotations on SO(3), as unit quaternions.
    rotations: Vec<[[f64; 3]; 3]>,
    initial_cost: f64,
    final_cost: f64,
    ceres_iterations: usize,
    ceres_termination: String,
}

fn read<T: serde::de::DeserializeOwned>(path: &str) -> T {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!("{path}: {e} (scripts/ba_pycolmap_fixtures.py writes it, see its docstring)")
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The problem as pycolmap saw it: the file's intrinsics, translations, points and
/// observations with pycolmap's start rotations.
fn problem(p: &Problem, rotations: &[[[f64; 3]; 3]]) -> BundleAdjustmentProblem {
    assert_eq!(rotations.len(), p.cameras.len(), "{}", p.name);
    let cameras = p
        .cameras
        .iter()
        .zip(rotations)
        .map(|(c, r)| {
            let model = CameraModel::from_colmap("PINHOLE", &c.params, p.width, p.height).unwrap();
            let rotation = Matrix3::from_fn(|i, j| r[i][j]);
            LensCamera::new(model, Pose::new(rotation, Vector3::from(c.translation))).unwrap()
        })
        .collect();
    BundleAdjustmentProblem {
        cameras,
        points_in_world: p.points.iter().map(|x| Vector3::from(*x)).collect(),
        observations: p
            .observations
            .iter()
            .map(|&(camera, point, u, v)| Observation::new(camera, point, Vector2::new(u, v)))
            .collect(),
    }
}

/// pycolmap's function, gradient and parameter tolerances (scripts/ba_pycolmap_fixtures.py):
/// trilab runs with the same, `function_tolerance`, `gradient_tolerance` and
/// `step_tolerance` at 1e-15.
const SOLVER_TOLERANCE: f64 = 1e-15;

/// trilab's final cost is within `TOLERANCE` relative of pycolmap's on every problem, and
/// never above it by more.
///
/// Both minimise the same cost on the same problem from the same start (the start costs
/// agree to 1e-12), with different gauges (trilab: camera 0 and `|c1 - c0|` fixed;
/// COLMAP: camera 0 and one coordinate of camera 1's translation), which does not change
/// the minimum, and with the same stopping tolerances. Measured on the five problems
/// (pycolmap 4.2.1, Ceres 2.2.0; trilab on x86-64), trilab minus pycolmap relative to
/// pycolmap: squared 1.8e-15, 3.0e-15 and -5.8e-16, Huber -2.0e-15, Cauchy -2.4e-14
/// (trilab never above by more than 3e-15).
/// `TOLERANCE` is 1e-12, 40 times the largest of them: the two solvers stop within the
/// last digits of the same minimum, and with a robust loss both converge linearly, so each
/// stops a few 1e-14 from it. With trilab's default `function_tolerance` (1e-12) the
/// robust problems stop earlier, 1.3e-11 (Huber) and 7.8e-12 (Cauchy) above pycolmap:
/// under linear convergence the cost left to gain is several times the last decrease;
/// this tolerance would catch that.
const TOLERANCE: f64 = 1e-12;

#[test]
fn final_costs_match_pycolmap_bundle_adjuster() {
    let problems: Problems = read(PROBLEMS);
    let reference: Reference = read(PYCOLMAP);
    assert_eq!(
        reference.problems.len(),
        problems.problems.len(),
        "{PYCOLMAP}: one entry per problem of {PROBLEMS}"
    );
    let mut compared = 0;
    for (p, solved) in problems.problems.iter().zip(&reference.problems) {
        let adjusted = match solved {
            Solved::Adjusted(adjusted) => adjusted,
            Solved::Skipped { name, skipped } => {
                assert_eq!(name, &p.name);
                println!("{name}: not expressible in pycolmap: {skipped}");
                continue;
            }
        };
        assert_eq!(
            adjusted.name, p.name,
            "{PYCOLMAP}: problems in {PROBLEMS}'s order"
        );
        let options = BundleAdjustmentOptions {
            loss: p.loss,
            loss_scale_px: p.loss_scale_px,
            refine_intrinsics: if p.refine_intrinsics {
                IntrinsicsRefinement::All(RefinedIntrinsics::ALL)
            } else {
                IntrinsicsRefinement::Fixed
            },
            function_tolerance: SOLVER_TOLERANCE,
            gradient_tolerance: SOLVER_TOLERANCE,
            step_tolerance: SOLVER_TOLERANCE,
            // Huber's and Cauchy's reweighting converges linearly: room to reach the minimum.
            max_iterations: 1000,
            ..Default::default()
        };
        let report = adjust(&problem(p, &adjusted.rotations), &options)
            .unwrap()
            .report;
        let relative = (report.final_cost - adjusted.final_cost) / adjusted.final_cost;
        println!(
            "{}: trilab {:.15e}, pycolmap {} {:.15e} ({} Ceres iterations, {}), relative \
             {relative:.2e}, {report:?}",
            p.name,
            report.final_cost,
            reference.pycolmap,
            adjusted.final_cost,
            adjusted.ceres_iterations,
            adjusted.ceres_termination
        );
        assert!(
            (report.initial_cost - adjusted.initial_cost).abs() <= 1e-12 * adjusted.initial_cost,
            "{}: start cost {} vs pycolmap's {}",
            p.name,
            report.initial_cost,
            adjusted.initial_cost
        );
        assert!(
            matches!(
                report.termination,
                Termination::ConvergedCost
                    | Termination::ConvergedStep
                    | Termination::ConvergedGradient
            ),
            "{}: {report:?}",
            p.name
        );
        assert!(
            relative <= TOLERANCE,
            "{}: trilab {} above pycolmap {} (relative {relative:.2e})",
            p.name,
            report.final_cost,
            adjusted.final_cost
        );
        assert!(
            relative.abs() <= TOLERANCE,
            "{}: trilab {} vs pycolmap {} (relative {relative:.2e})",
            p.name,
            report.final_cost,
            adjusted.final_cost
        );
        compared += 1;
    }
    assert!(compared > 0, "{PYCOLMAP}: every problem skipped");
}
