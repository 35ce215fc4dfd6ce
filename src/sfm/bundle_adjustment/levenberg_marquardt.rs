//! Levenberg-Marquardt on the reprojection errors of every camera and point: the
//! iteration, its damping and its stopping tests; each step's normal equations, with the
//! points eliminated by the Schur complement, are `normal_equations.rs`.

use std::ops::Range;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::chunks::{OBSERVATION_CHUNK, in_chunks};
use super::normal_equations::{Linearization, NormalEquations, Reduced, Step};
use super::parametrization::{CameraParameters, Parametrization, has_single_focal};
use super::problem::validate;
use super::projection;
use super::{BundleAdjustmentError, BundleAdjustmentOptions, BundleAdjustmentProblem, loss};
use crate::geometry::{CameraModel, Intrinsics, LensCamera, Pose, rotation};

/// Why the iteration stopped (see [`BundleAdjustmentOptions`] for the tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    ConvergedCost,
    ConvergedStep,
    ConvergedGradient,
    MaxIterations,
    NoProgress,
}

/// What the adjustment did. Costs are `sum rho(s)` over all observations, `s` the squared
/// reprojection error in px^2 (the plain sum of squares without a robust loss).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BundleAdjustmentReport {
    /// Linear solves, accepted or not.
    pub iterations: usize,
    pub initial_cost: f64,
    pub final_cost: f64,
    pub termination: Termination,
}

/// The refined cameras (same order and lens models; refined intrinsics written into the
/// models' params) and points, the report, and the points that ended behind a camera that
/// observes them (depth `<= 0`), by index, ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct Adjustment {
    pub cameras: Vec<LensCamera>,
    pub points_in_world: Vec<Vector3<f64>>,
    pub report: BundleAdjustmentReport,
    pub points_behind_camera: Vec<usize>,
}

/// The damping never falls below this, so the damped system stays positive definite.
const MIN_DAMPING: f64 = 1e-15;

pub(super) struct Solver<'a> {
    problem: &'a BundleAdjustmentProblem,
    options: &'a BundleAdjustmentOptions,
    equations: NormalEquations<'a>,
}

/// Adjusts every camera pose and point (and the intrinsics the options free) to minimise
/// the sum over observations of `rho(|pi(camera, X) - pixel|^2)`.
///
/// # Method
/// Levenberg-Marquardt with Marquardt's scaling: each step solves
/// `(H + lambda diag(H)) h = -g` for the Gauss-Newton `H = J^T W J`, `g = J^T W e` with
/// analytic Jacobians (`projection.rs`) and loss weights `W = rho'(s)` (iteratively
/// reweighted least squares; the gradient is exact, so the minimum is the robust cost's,
/// and Triggs' second-order correction, which can make `H` indefinite, is not applied).
/// The 3x3 point blocks are eliminated (the Schur complement), the reduced camera system is
/// dense and solved by Cholesky, the points are back-substituted. A step is accepted when
/// it lowers the cost; `lambda` follows Nielsen's rule (times `max(1/3, 1 - (2r - 1)^3)` on
/// acceptance, `r` the ratio of actual to predicted decrease, else times 2, 4, 8, ...).
///
/// # Gauge
/// Camera 0's pose is held fixed and the distance between the centres of cameras 0 and 1
/// is held at its starting value (camera 1's centre moves on that sphere about camera 0's):
/// see `parametrization.rs`.
///
/// # Errors
/// Invalid options ([`BundleAdjustmentOptions::check`]) or problem (see
/// [`BundleAdjustmentError`]), an observation that does not project at the start.
pub fn adjust(
    problem: &BundleAdjustmentProblem,
    options: &BundleAdjustmentOptions,
) -> Result<Adjustment, BundleAdjustmentError> {
    let (solver, mut cameras) = Solver::new(problem, options)?;
    let mut points = problem.points_in_world.clone();
    let report = solver.run(&mut cameras, &mut points)?;
    let points_behind_camera = solver.points_behind(&cameras, &points);
    let cameras = problem
        .cameras
        .iter()
        .zip(&cameras)
        .enumerate()
        .map(|(index, (camera, refined))| refined_camera(index, camera, refined))
        .collect::<Result<_, _>>()?;
    Ok(Adjustment {
        cameras,
        points_in_world: points,
        report,
        points_behind_camera,
    })
}

impl<'a> Solver<'a> {
    /// The solver of a checked problem, and its cameras' starting parameters.
    pub(super) fn new(
        problem: &'a BundleAdjustmentProblem,
        options: &'a BundleAdjustmentOptions,
    ) -> Result<(Self, Vec<CameraParameters>), BundleAdjustmentError> {
        options.check()?;
        let tracks = validate(problem, options)?;
        let cameras: Vec<CameraParameters> =
            problem.cameras.iter().map(CameraParameters::of).collect();
        let parametrization =
            Parametrization::new(&problem.cameras, &cameras, &options.refine_intrinsics);
        Ok((
            Self {
                problem,
                options,
                equations: NormalEquations::new(problem, options, tracks, parametrization),
            },
            cameras,
        ))
    }

    /// The free camera parameters (the size of the reduced camera system).
    pub(super) fn camera_parameters(&self) -> usize {
        self.equations.parametrization.camera_parameters
    }

    /// Point `p`'s observations: their positions in track order (the index of their
    /// [`Linearization::w`]) and their indices in the problem.
    pub(super) fn track(&self, p: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let tracks = &self.equations.tracks;
        (tracks.start[p]..tracks.start[p + 1]).map(|position| (position, tracks.order[position]))
    }

    /// Where camera `camera`'s free parameters sit in the camera block: offset and count.
    pub(super) fn layout(&self, camera: usize) -> (usize, usize) {
        let layout = self.equations.parametrization.layouts[camera];
        (layout.offset, layout.count)
    }

    fn run(
        &self,
        cameras: &mut [CameraParameters],
        points: &mut [Vector3<f64>],
    ) -> Result<BundleAdjustmentReport, BundleAdjustmentError> {
        let options = self.options;
        let equations = &self.equations;
        let mut model = equations.linearization();
        let mut cost = equations.linearize(cameras, points, &mut model)?;
        let initial_cost = cost;
        let report = |iterations, cost, termination| BundleAdjustmentReport {
            iterations,
            initial_cost,
            final_cost: cost,
            termination,
        };
        if cost <= options.absolute_cost_tolerance {
            return Ok(report(0, cost, Termination::ConvergedCost));
        }
        if self.gradient_converged(&model) {
            return Ok(report(0, cost, Termination::ConvergedGradient));
        }
        let mut reduced = equations.reduced();
        let mut step = Step::zeros(self.camera_parameters(), points.len());
        let mut candidate_cameras = cameras.to_vec();
        let mut candidate_points = points.to_vec();
        let mut damping = options.initial_damping;
        let mut growth = 2.0;
        for iteration in 1..=options.max_iterations {
            if !equations.solve(&model, damping, &mut reduced, &mut step) {
                damping *= growth;
                growth *= 2.0;
                if damping > options.max_damping {
                    return Ok(report(iteration, cost, Termination::NoProgress));
                }
                continue;
            }
            let tolerance = options.step_tolerance;
            let small_step = step.squared_norm.sqrt()
                <= tolerance * (self.squared_norm(cameras, points).sqrt() + tolerance);
            let candidate_cost = if self.apply(
                cameras,
                points,
                &step,
                &mut candidate_cameras,
                &mut candidate_points,
            ) {
                self.cost(&candidate_cameras, &candidate_points)
                    .unwrap_or(f64::INFINITY)
            } else {
                f64::INFINITY
            };
            if candidate_cost < cost {
                cameras.copy_from_slice(&candidate_cameras);
                points.copy_from_slice(&candidate_points);
                let decrease = cost - candidate_cost;
                cost = candidate_cost;
                let ratio = decrease / step.predicted_decrease;
                damping = (damping * (1.0 / 3.0f64).max(1.0 - (2.0 * ratio - 1.0).powi(3)))
                    .max(MIN_DAMPING);
                growth = 2.0;
                if cost <= options.absolute_cost_tolerance
                    || decrease <= options.function_tolerance * (cost + decrease)
                {
                    return Ok(report(iteration, cost, Termination::ConvergedCost));
                }
                if small_step {
                    return Ok(report(iteration, cost, Termination::ConvergedStep));
                }
                equations.linearize(cameras, points, &mut model)?;
                if self.gradient_converged(&model) {
                    return Ok(report(iteration, cost, Termination::ConvergedGradient));
                }
            } else {
                if small_step {
                    return Ok(report(iteration, cost, Termination::ConvergedStep));
                }
                // MINPACK's test: neither the model nor the cost expects a relative decrease
                // above the tolerance (the cost is at its rounding floor).
                let floor = options.function_tolerance * cost;
                if step.predicted_decrease <= floor && (candidate_cost - cost).abs() <= floor {
                    return Ok(report(iteration, cost, Termination::ConvergedCost));
                }
                damping *= growth;
                growth *= 2.0;
                if damping > options.max_damping {
                    return Ok(report(iteration, cost, Termination::NoProgress));
                }
            }
        }
        Ok(report(
            options.max_iterations,
            cost,
            Termination::MaxIterations,
        ))
    }

    /// The cost, `None` when an observation does not project.
    fn cost(&self, cameras: &[CameraParameters], points: &[Vector3<f64>]) -> Option<f64> {
        let observations = &self.problem.observations;
        let partial = |range: Range<usize>| -> Option<f64> {
            let mut cost = 0.0;
            for o in &observations[range] {
                let residual = projection::residual(
                    self.problem.cameras[o.camera].model(),
                    &cameras[o.camera],
                    &points[o.point],
                    &o.pixel,
                )?;
                cost += loss::evaluate(
                    self.options.loss,
                    self.options.loss_scale_px,
                    residual.norm_squared(),
                )
                .0;
            }
            Some(cost)
        };
        let cost = in_chunks(observations.len(), OBSERVATION_CHUNK, partial)
            .into_iter()
            .sum::<Option<f64>>()?;
        cost.is_finite().then_some(cost)
    }

    /// The cost and the Gauss-Newton model at the given estimate.
    pub(super) fn linearize(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
    ) -> Result<(f64, Linearization), BundleAdjustmentError> {
        let mut model = self.equations.linearization();
        let cost = self.equations.linearize(cameras, points, &mut model)?;
        Ok((cost, model))
    }

    /// The damped reduced camera system of `model` at damping `lambda` (the Schur
    /// complement of the point blocks), `None` when a point block is not positive definite.
    pub(super) fn reduce(&self, model: &Linearization, lambda: f64) -> Option<Reduced> {
        let mut reduced = self.equations.reduced();
        self.equations
            .reduce(model, lambda, &mut reduced)
            .then_some(reduced)
    }

    /// The estimate moved by `step` into `moved_cameras` and `moved_points`, `false` when a
    /// focal length would not stay positive.
    fn apply(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
        step: &Step,
        moved_cameras: &mut [CameraParameters],
        moved_points: &mut [Vector3<f64>],
    ) -> bool {
        for (index, (camera, moved)) in cameras.iter().zip(moved_cameras.iter_mut()).enumerate() {
            match self
                .equations
                .parametrization
                .retract(index, camera, step.cameras.as_slice())
            {
                Some(retracted) => *moved = retracted,
                None => return false,
            }
        }
        for ((p, h), moved) in points.iter().zip(&step.points).zip(moved_points.iter_mut()) {
            *moved = p + h;
        }
        true
    }

    fn squared_norm(&self, cameras: &[CameraParameters], points: &[Vector3<f64>]) -> f64 {
        let cameras: f64 = cameras
            .iter()
            .enumerate()
            .map(|(index, camera)| self.equations.parametrization.squared_norm(index, camera))
            .sum();
        cameras + points.iter().map(|p| p.norm_squared()).sum::<f64>()
    }

    /// MINPACK's `gtol` test: the largest cosine between the weighted residual vector and a
    /// column of the weighted Jacobian against the tolerance.
    fn gradient_converged(&self, model: &Linearization) -> bool {
        model.largest_gradient_cosine() <= self.options.gradient_tolerance
    }

    fn points_behind(&self, cameras: &[CameraParameters], points: &[Vector3<f64>]) -> Vec<usize> {
        let mut behind: Vec<usize> = self
            .problem
            .observations
            .iter()
            .filter(|o| {
                let camera = &cameras[o.camera];
                let depth = (camera.cam_from_world * (points[o.point] - camera.center_in_world)).z;
                !(depth > 0.0)
            })
            .map(|o| o.point)
            .collect();
        behind.sort_unstable();
        behind.dedup();
        behind
    }
}

/// The input camera with the adjusted pose and intrinsics (lens distortion unchanged).
fn refined_camera(
    index: usize,
    camera: &LensCamera,
    refined: &CameraParameters,
) -> Result<LensCamera, BundleAdjustmentError> {
    let invalid = |reason: String| BundleAdjustmentError::InvalidRefinedCamera {
        camera: index,
        reason,
    };
    let model = camera.model();
    let model = if refined.intrinsics == *model.intrinsics() {
        *model
    } else {
        with_intrinsics(model, &refined.intrinsics).map_err(|e| invalid(e.to_string()))?
    };
    let start = CameraParameters::of(camera);
    // A pose that did not move (camera 0's) is returned exactly as given.
    let pose = if (refined.cam_from_world, refined.center_in_world)
        == (start.cam_from_world, start.center_in_world)
    {
        *camera.pinhole().cam_from_world()
    } else {
        Pose::from_center(
            rotation::project_to_so3(&refined.cam_from_world),
            refined.center_in_world,
        )
    };
    LensCamera::new(model, pose).map_err(|e| invalid(e.to_string()))
}

/// `model` with the focal lengths and principal point of `k` (skew and distortion kept).
fn with_intrinsics(
    model: &CameraModel,
    k: &Intrinsics,
) -> Result<CameraModel, crate::geometry::CameraModelError> {
    let mut params = model.params().to_vec();
    match model.image_size() {
        None => {
            let distortion = params.split_off(4);
            CameraModel::from_opencv(*k, &distortion)
        }
        Some((width, height)) => {
            if has_single_focal(model) {
                params[..3].copy_from_slice(&[k.fx, k.cx, k.cy]);
            } else {
                params[..4].copy_from_slice(&[k.fx, k.fy, k.cx, k.cy]);
            }
            CameraModel::new(model.id(), &params, width, height)
        }
    }
}
