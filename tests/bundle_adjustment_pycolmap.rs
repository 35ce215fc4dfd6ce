//! `sfm::bundle_adjustment::adjust` against pycolmap's bundle adjuster (Ceres
//! Levenberg-Marquardt) on the problems of tests/fixtures/bundle-adjustment/problems.json,
//! from the same start: pycolmap.json, written by scripts/ba_pycolmap_fixtures.py, holds
//! pycolmap's final cost of each problem in trilab's units (`sum rho(|e|^2)`, recomputed
//! from pycolmap's refined reconstruction) and the rotations it started from.

use serde::Deserialize;
use trilab::sfm::bundle_adjustment::{BundleAdjustmentOptions, adjust};

#[path = "common/ba_fixture.rs"]
mod ba_fixture;
use ba_fixture::{PROBLEMS, assert_matches, problems, read};

const PYCOLMAP: &str = "tests/fixtures/bundle-adjustment/pycolmap.json";
const SCRIPT: &str = "scripts/ba_pycolmap_fixtures.py";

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
    let problems = problems();
    let reference: Reference = read(PYCOLMAP, SCRIPT);
    assert_eq!(
        reference.problems.len(),
        problems.len(),
        "{PYCOLMAP}: one entry per problem of {PROBLEMS}"
    );
    let mut compared = 0;
    for (p, solved) in problems.iter().zip(&reference.problems) {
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
            function_tolerance: SOLVER_TOLERANCE,
            gradient_tolerance: SOLVER_TOLERANCE,
            step_tolerance: SOLVER_TOLERANCE,
            ..p.options()
        };
        let report = adjust(&p.problem(Some(&adjusted.rotations)), &options)
            .unwrap()
            .report;
        println!(
            "{}: pycolmap {}, {} Ceres iterations, {}",
            p.name, reference.pycolmap, adjusted.ceres_iterations, adjusted.ceres_termination
        );
        assert_matches(
            "pycolmap",
            &p.name,
            &report,
            (adjusted.initial_cost, adjusted.final_cost),
            TOLERANCE,
        );
        compared += 1;
    }
    assert!(compared > 0, "{PYCOLMAP}: every problem skipped");
}
