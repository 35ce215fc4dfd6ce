//! The bundle adjustment problems of tests/fixtures/bundle-adjustment/problems.json
//! (written by scripts/ba_fixtures.py), as trilab adjusts them, and the check of trilab's
//! result against a reference solver's from the same start.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Deserialize;
use trilab::geometry::{CameraModel, LensCamera, Pose};
use trilab::sfm::bundle_adjustment::{
    BundleAdjustmentOptions, BundleAdjustmentProblem, BundleAdjustmentReport, IntrinsicsRefinement,
    Loss, Observation, RefinedIntrinsics, Termination,
};

pub const PROBLEMS: &str = "tests/fixtures/bundle-adjustment/problems.json";

#[derive(Deserialize)]
struct Problems {
    problems: Vec<FixtureProblem>,
}

#[derive(Deserialize)]
pub struct FixtureCamera {
    pub params: [f64; 4],
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

/// One problem with scipy's `least_squares` costs on it.
#[derive(Deserialize)]
pub struct FixtureProblem {
    pub name: String,
    pub width: u64,
    pub height: u64,
    pub cameras: Vec<FixtureCamera>,
    pub points: Vec<[f64; 3]>,
    pub observations: Vec<(usize, usize, f64, f64)>,
    pub loss: Loss,
    pub loss_scale_px: f64,
    pub refine_intrinsics: bool,
    // scipy's costs: the pycolmap comparison starts elsewhere and reads its own.
    #[allow(dead_code, reason = "read by the scipy comparison only")]
    pub initial_cost: f64,
    #[allow(dead_code, reason = "read by the scipy comparison only")]
    pub final_cost: f64,
}

/// The JSON file at `path`; a missing file names the script that writes it.
pub fn read<T: serde::de::DeserializeOwned>(path: &str, script: &str) -> T {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{path}: {e} ({script} writes it, see its docstring)"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Every problem of the fixture.
pub fn problems() -> Vec<FixtureProblem> {
    read::<Problems>(PROBLEMS, "scripts/ba_fixtures.py").problems
}

impl FixtureProblem {
    /// The problem with PINHOLE cameras, starting from `rotations` when given (one per
    /// camera), from the file's rotations otherwise.
    pub fn problem(&self, rotations: Option<&[[[f64; 3]; 3]]>) -> BundleAdjustmentProblem {
        if let Some(rotations) = rotations {
            assert_eq!(rotations.len(), self.cameras.len(), "{}", self.name);
        }
        let cameras = self
            .cameras
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let r = rotations.map_or(&c.rotation, |r| &r[i]);
                let model = CameraModel::from_colmap("PINHOLE", &c.params, self.width, self.height)
                    .unwrap();
                let rotation = Matrix3::from_fn(|i, j| r[i][j]);
                LensCamera::new(model, Pose::new(rotation, Vector3::from(c.translation))).unwrap()
            })
            .collect();
        BundleAdjustmentProblem {
            cameras,
            points_in_world: self.points.iter().map(|x| Vector3::from(*x)).collect(),
            observations: self
                .observations
                .iter()
                .map(|&(camera, point, u, v)| Observation::new(camera, point, Vector2::new(u, v)))
                .collect(),
        }
    }

    /// The problem's loss and intrinsics refinement, with room to converge (Huber's and
    /// Cauchy's reweighting converges linearly).
    pub fn options(&self) -> BundleAdjustmentOptions {
        BundleAdjustmentOptions {
            loss: self.loss,
            loss_scale_px: self.loss_scale_px,
            refine_intrinsics: if self.refine_intrinsics {
                IntrinsicsRefinement::All(RefinedIntrinsics::ALL)
            } else {
                IntrinsicsRefinement::Fixed
            },
            max_iterations: 1000,
            ..Default::default()
        }
    }
}

/// trilab's adjustment of problem `name` started at the reference's start cost (1e-12
/// relative), converged, and ended within `tolerance` relative of the reference's final
/// cost, either side.
pub fn assert_matches(
    peer: &str,
    name: &str,
    report: &BundleAdjustmentReport,
    (initial_cost, final_cost): (f64, f64),
    tolerance: f64,
) {
    let relative = (report.final_cost - final_cost) / final_cost;
    println!(
        "{name}: trilab {:.15e}, {peer} {final_cost:.15e}, relative {relative:.2e}, {report:?}",
        report.final_cost
    );
    assert!(
        (report.initial_cost - initial_cost).abs() <= 1e-12 * initial_cost,
        "{name}: start cost {} vs {peer}'s {initial_cost}",
        report.initial_cost
    );
    assert!(
        matches!(
            report.termination,
            Termination::ConvergedCost
                | Termination::ConvergedStep
                | Termination::ConvergedGradient
        ),
        "{name}: {report:?}"
    );
    assert!(
        relative.abs() <= tolerance,
        "{name}: trilab {} vs {peer} {final_cost} (relative {relative:.2e})",
        report.final_cost
    );
}
