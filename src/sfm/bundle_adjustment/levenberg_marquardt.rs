//! Levenberg-Marquardt on the reprojection errors of every camera and point, with the
//! points eliminated by the Schur complement.

use std::ops::Range;

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::parametrization::{CameraJacobian, CameraParameters, Parametrization, has_single_focal};
use super::problem::{PointTracks, validate};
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

/// Diagonal of `J^T J` clamped into this range before it scales the damping (as Ceres).
const MIN_DIAGONAL: f64 = 1e-6;
const MAX_DIAGONAL: f64 = 1e32;
/// The damping never falls below this, so the damped system stays positive definite.
const MIN_DAMPING: f64 = 1e-15;

pub(super) type PointBlock = SMatrix<f64, 10, 3>;

/// The Gauss-Newton model at the current estimate: `H = J^T W J` in blocks and
/// `g = J^T W e`, `W` the loss weights `rho'(s)`.
pub(super) struct Linearization {
    /// Camera-camera blocks of `H` (block diagonal), dense.
    u: DMatrix<f64>,
    camera_gradient: DVector<f64>,
    /// Per point, `V_p` and its gradient.
    v: Vec<Matrix3<f64>>,
    point_gradient: Vec<Vector3<f64>>,
    /// Per observation in track order (`PointTracks::order`), `W_o = w J_c^T J_p` (first
    /// `count` rows of its camera).
    pub(super) w: Vec<PointBlock>,
    /// `sum w s`, the squared norm of the weighted residual vector.
    weighted_squared: f64,
}

/// The reduced camera system `S h_c = rhs` of a damped model and what the back
/// substitution of the points needs.
pub(super) struct Reduced {
    /// `U + D_c - sum_p W_p (V_p + D_p)^-1 W_p^T`.
    pub(super) s: DMatrix<f64>,
    rhs: DVector<f64>,
    /// Per point, `(V_p + D_p)^-1`.
    pub(super) inverses: Vec<Matrix3<f64>>,
    camera_damping: DVector<f64>,
    point_damping: Vec<Vector3<f64>>,
}

/// The part of the reduced camera system that a range of points contributes.
struct Eliminated {
    /// `sum_p W_p (V_p + D_p)^-1 W_p^T`.
    s: DMatrix<f64>,
    /// `sum_p W_p (V_p + D_p)^-1 g_p`.
    rhs: DVector<f64>,
    inverses: Vec<Matrix3<f64>>,
    point_damping: Vec<Vector3<f64>>,
}

/// Points per task of the linearisation and the elimination, and observations per task of
/// the cost. The tasks' partial sums are added in task order, so a result does not depend
/// on the number of threads; a problem of one chunk runs on the calling thread.
const POINT_CHUNK: usize = 512;
const OBSERVATION_CHUNK: usize = 2048;

/// `f` of each consecutive range of `chunk` items of `0..len`, in order; on rayon's pool
/// when there are several.
fn in_chunks<T: Send>(len: usize, chunk: usize, f: impl Fn(Range<usize>) -> T + Sync) -> Vec<T> {
    let ranges: Vec<Range<usize>> = (0..len)
        .step_by(chunk)
        .map(|start| start..(start + chunk).min(len))
        .collect();
    if ranges.len() <= 1 {
        ranges.into_iter().map(f).collect()
    } else {
        ranges.into_par_iter().map(&f).collect()
    }
}

/// The lower of a failing observation and the lowest one found so far.
fn lowest(found: Option<usize>, observation: usize) -> Option<usize> {
    Some(found.map_or(observation, |f| f.min(observation)))
}

/// A damped Gauss-Newton step.
struct Step {
    cameras: DVector<f64>,
    points: Vec<Vector3<f64>>,
    /// The decrease of the model `F + 2 g^T h + h^T H h` of the cost.
    predicted_decrease: f64,
    squared_norm: f64,
}

pub(super) struct Solver<'a> {
    problem: &'a BundleAdjustmentProblem,
    options: &'a BundleAdjustmentOptions,
    tracks: PointTracks,
    parametrization: Parametrization,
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
                tracks,
                parametrization,
            },
            cameras,
        ))
    }

    /// The free camera parameters (the size of the reduced camera system).
    pub(super) fn camera_parameters(&self) -> usize {
        self.parametrization.camera_parameters
    }

    /// Point `p`'s observations: their positions in track order (the index of their
    /// [`Linearization::w`]) and their indices in the problem.
    pub(super) fn track(&self, p: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        (self.tracks.start[p]..self.tracks.start[p + 1])
            .map(|position| (position, self.tracks.order[position]))
    }

    /// Where camera `camera`'s free parameters sit in the camera block: offset and count.
    pub(super) fn layout(&self, camera: usize) -> (usize, usize) {
        let layout = self.parametrization.layouts[camera];
        (layout.offset, layout.count)
    }

    fn run(
        &self,
        cameras: &mut [CameraParameters],
        points: &mut [Vector3<f64>],
    ) -> Result<BundleAdjustmentReport, BundleAdjustmentError> {
        let options = self.options;
        let (mut cost, mut model) = self.linearize(cameras, points)?;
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
        let mut damping = options.initial_damping;
        let mut growth = 2.0;
        for iteration in 1..=options.max_iterations {
            let Some(step) = self.solve(&model, damping) else {
                damping *= growth;
                growth *= 2.0;
                if damping > options.max_damping {
                    return Ok(report(iteration, cost, Termination::NoProgress));
                }
                continue;
            };
            let tolerance = options.step_tolerance;
            let small_step = step.squared_norm.sqrt()
                <= tolerance * (self.squared_norm(cameras, points).sqrt() + tolerance);
            let candidate = self.apply(cameras, points, &step);
            let candidate_cost = candidate
                .as_ref()
                .and_then(|(c, p)| self.cost(c, p))
                .unwrap_or(f64::INFINITY);
            if candidate_cost < cost {
                let (new_cameras, new_points) = candidate.expect("a finite cost has a candidate");
                cameras.copy_from_slice(&new_cameras);
                points.copy_from_slice(&new_points);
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
                model = self.linearize(cameras, points)?.1;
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

    pub(super) fn linearize(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
    ) -> Result<(f64, Linearization), BundleAdjustmentError> {
        let n = self.parametrization.camera_parameters;
        let partials = in_chunks(points.len(), POINT_CHUNK, |range| {
            self.linearize_points(cameras, points, range)
        });
        let mut model = Linearization {
            u: DMatrix::zeros(n, n),
            camera_gradient: DVector::zeros(n),
            v: Vec::with_capacity(points.len()),
            point_gradient: Vec::with_capacity(points.len()),
            w: Vec::with_capacity(self.tracks.order.len()),
            weighted_squared: 0.0,
        };
        let mut cost = 0.0;
        let mut failed = None;
        for partial in partials {
            match partial {
                Ok((part_cost, part)) => {
                    cost += part_cost;
                    model.weighted_squared += part.weighted_squared;
                    model.u += &part.u;
                    model.camera_gradient += &part.camera_gradient;
                    model.v.extend(part.v);
                    model.point_gradient.extend(part.point_gradient);
                    model.w.extend(part.w);
                }
                // The lowest failing observation, whatever the chunking.
                Err(observation) => failed = lowest(failed, observation),
            }
        }
        match failed {
            Some(observation) => Err(BundleAdjustmentError::InitialProjection { observation }),
            None => Ok((cost, model)),
        }
    }

    /// The terms of the points in `range` (their `V_p`, gradients and `W_o`) and their
    /// contributions to the camera blocks; `Err` the lowest observation that does not
    /// project.
    fn linearize_points(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
        range: Range<usize>,
    ) -> Result<(f64, Linearization), usize> {
        let n = self.parametrization.camera_parameters;
        let observations = &self.problem.observations;
        let positions = self.tracks.start[range.start]..self.tracks.start[range.end];
        let mut part = Linearization {
            u: DMatrix::zeros(n, n),
            camera_gradient: DVector::zeros(n),
            v: vec![Matrix3::zeros(); range.len()],
            point_gradient: vec![Vector3::zeros(); range.len()],
            w: vec![PointBlock::zeros(); positions.len()],
            weighted_squared: 0.0,
        };
        let mut cost = 0.0;
        let mut failed: Option<usize> = None;
        for (local, p) in range.clone().enumerate() {
            for position in self.tracks.start[p]..self.tracks.start[p + 1] {
                let index = self.tracks.order[position];
                let o = &observations[index];
                let camera = &cameras[o.camera];
                let Some((residual, full, jp)) = projection::linearize(
                    self.problem.cameras[o.camera].model(),
                    camera,
                    &points[p],
                    &o.pixel,
                ) else {
                    failed = lowest(failed, index);
                    continue;
                };
                let s = residual.norm_squared();
                let (value, weight) =
                    loss::evaluate(self.options.loss, self.options.loss_scale_px, s);
                cost += value;
                part.weighted_squared += weight * s;
                part.v[local] += jp.transpose() * jp * weight;
                part.point_gradient[local] += jp.transpose() * residual * weight;
                let layout = self.parametrization.layouts[o.camera];
                if layout.count == 0 {
                    continue;
                }
                let jc: CameraJacobian = self.parametrization.reduce(o.camera, camera, &full);
                part.w[position - positions.start] = jc.transpose() * jp * weight;
                let (offset, k) = (layout.offset, layout.count);
                for r in 0..k {
                    let column_r = jc.column(r);
                    part.camera_gradient[offset + r] += column_r.dot(&residual) * weight;
                    for c in 0..k {
                        part.u[(offset + r, offset + c)] += column_r.dot(&jc.column(c)) * weight;
                    }
                }
            }
        }
        match failed {
            Some(observation) => Err(observation),
            None => Ok((cost, part)),
        }
    }

    /// The damped reduced camera system of `model` at damping `lambda` (the Schur
    /// complement of the point blocks), `None` when a point block is not positive definite.
    pub(super) fn reduce(&self, model: &Linearization, lambda: f64) -> Option<Reduced> {
        let n = self.parametrization.camera_parameters;
        let mut s = model.u.clone();
        let mut camera_damping = DVector::zeros(n);
        for i in 0..n {
            camera_damping[i] = lambda * model.u[(i, i)].clamp(MIN_DIAGONAL, MAX_DIAGONAL);
            s[(i, i)] += camera_damping[i];
        }
        let mut rhs = -&model.camera_gradient;
        let mut inverses = Vec::with_capacity(model.v.len());
        let mut point_damping = Vec::with_capacity(model.v.len());
        for part in in_chunks(model.v.len(), POINT_CHUNK, |range| {
            self.eliminate_points(model, lambda, range)
        }) {
            let part = part?;
            s -= &part.s;
            rhs += &part.rhs;
            inverses.extend(part.inverses);
            point_damping.extend(part.point_damping);
        }
        Some(Reduced {
            s,
            rhs,
            inverses,
            camera_damping,
            point_damping,
        })
    }

    /// The points of `range` eliminated: `sum_p W_p (V_p + D_p)^-1 W_p^T` in `s`, the
    /// matching `sum_p W_p (V_p + D_p)^-1 g_p` in `rhs`, and each point's inverse and
    /// damping.
    fn eliminate_points(
        &self,
        model: &Linearization,
        lambda: f64,
        range: Range<usize>,
    ) -> Option<Eliminated> {
        let n = self.parametrization.camera_parameters;
        let layouts = &self.parametrization.layouts;
        let observations = &self.problem.observations;
        let mut s = DMatrix::zeros(n, n);
        let mut rhs = DVector::zeros(n);
        let mut inverses = Vec::with_capacity(range.len());
        let mut point_damping = Vec::with_capacity(range.len());
        let mut scaled: Vec<PointBlock> = Vec::new();
        let s_data = s.as_mut_slice();
        for p in range {
            let v = &model.v[p];
            let damping =
                Vector3::from_fn(|i, _| lambda * v[(i, i)].clamp(MIN_DIAGONAL, MAX_DIAGONAL));
            let inverse = (v + Matrix3::from_diagonal(&damping)).cholesky()?.inverse();
            inverses.push(inverse);
            point_damping.push(damping);
            let positions = self.tracks.start[p]..self.tracks.start[p + 1];
            scaled.clear();
            scaled.extend(model.w[positions.clone()].iter().map(|w| w * inverse));
            let gp = &model.point_gradient[p];
            for (ia, a) in positions.clone().enumerate() {
                let la = layouts[observations[self.tracks.order[a]].camera];
                if la.count == 0 {
                    continue;
                }
                let ta = &scaled[ia];
                for r in 0..la.count {
                    rhs[la.offset + r] += ta[(r, 0)] * gp.x + ta[(r, 1)] * gp.y + ta[(r, 2)] * gp.z;
                }
                for b in a..positions.end {
                    let lb = layouts[observations[self.tracks.order[b]].camera];
                    if lb.count == 0 {
                        continue;
                    }
                    let wb = &model.w[b];
                    let mirror = a != b;
                    for r in 0..la.count {
                        let (t0, t1, t2) = (ta[(r, 0)], ta[(r, 1)], ta[(r, 2)]);
                        for c in 0..lb.count {
                            let value = t0 * wb[(c, 0)] + t1 * wb[(c, 1)] + t2 * wb[(c, 2)];
                            let (row, column) = (la.offset + r, lb.offset + c);
                            s_data[column * n + row] += value;
                            if mirror {
                                s_data[row * n + column] += value;
                            }
                        }
                    }
                }
            }
        }
        Some(Eliminated {
            s,
            rhs,
            inverses,
            point_damping,
        })
    }

    /// The damped step of `model` at damping `lambda`, `None` when a system is not
    /// positive definite.
    fn solve(&self, model: &Linearization, lambda: f64) -> Option<Step> {
        let layouts = &self.parametrization.layouts;
        let observations = &self.problem.observations;
        let Reduced {
            s,
            rhs,
            inverses,
            camera_damping,
            point_damping,
        } = self.reduce(model, lambda)?;
        let cameras = s.cholesky()?.solve(&rhs);
        let mut predicted = -cameras.dot(&model.camera_gradient)
            + cameras.component_mul(&camera_damping).dot(&cameras);
        let mut squared_norm = cameras.norm_squared();
        let mut points = Vec::with_capacity(model.v.len());
        for (p, inverse) in inverses.iter().enumerate() {
            let mut right = -model.point_gradient[p];
            for position in self.tracks.start[p]..self.tracks.start[p + 1] {
                let layout = layouts[observations[self.tracks.order[position]].camera];
                let w = &model.w[position];
                for r in 0..layout.count {
                    let h = cameras[layout.offset + r];
                    right.x -= w[(r, 0)] * h;
                    right.y -= w[(r, 1)] * h;
                    right.z -= w[(r, 2)] * h;
                }
            }
            let step = inverse * right;
            predicted += -step.dot(&model.point_gradient[p])
                + step.component_mul(&point_damping[p]).dot(&step);
            squared_norm += step.norm_squared();
            points.push(step);
        }
        (predicted.is_finite() && squared_norm.is_finite()).then_some(Step {
            cameras,
            points,
            predicted_decrease: predicted,
            squared_norm,
        })
    }

    /// The estimate moved by `step`, `None` when a focal length would not stay positive.
    fn apply(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
        step: &Step,
    ) -> Option<(Vec<CameraParameters>, Vec<Vector3<f64>>)> {
        let moved_cameras = cameras
            .iter()
            .enumerate()
            .map(|(index, camera)| {
                self.parametrization
                    .retract(index, camera, step.cameras.as_slice())
            })
            .collect::<Option<Vec<_>>>()?;
        let moved_points = points
            .iter()
            .zip(&step.points)
            .map(|(p, h)| p + h)
            .collect();
        Some((moved_cameras, moved_points))
    }

    fn squared_norm(&self, cameras: &[CameraParameters], points: &[Vector3<f64>]) -> f64 {
        let cameras: f64 = cameras
            .iter()
            .enumerate()
            .map(|(index, camera)| self.parametrization.squared_norm(index, camera))
            .sum();
        cameras + points.iter().map(|p| p.norm_squared()).sum::<f64>()
    }

    /// The largest cosine between the weighted residual vector and a column of the
    /// weighted Jacobian, `|g_i| / (sqrt(H_ii) sqrt(sum w s))`, against the tolerance.
    fn gradient_converged(&self, model: &Linearization) -> bool {
        let residual_norm = model.weighted_squared.sqrt();
        if !(residual_norm > 0.0) {
            return true;
        }
        let cosine = |g: f64, h: f64| {
            if h > 0.0 {
                g.abs() / (h.sqrt() * residual_norm)
            } else {
                0.0
            }
        };
        let cameras = (0..model.camera_gradient.len())
            .map(|i| cosine(model.camera_gradient[i], model.u[(i, i)]));
        let points = model
            .v
            .iter()
            .zip(&model.point_gradient)
            .flat_map(|(v, g)| (0..3).map(move |i| cosine(g[i], v[(i, i)])));
        cameras.chain(points).fold(0.0, f64::max) <= self.options.gradient_tolerance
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
