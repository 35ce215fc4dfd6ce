use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

use super::{Estimate, TriangulationOptions, View};

/// The squared reprojection errors of one point, as Levenberg-Marquardt needs them.
pub(crate) trait Reprojection {
    /// The sum of squared pixel reprojection errors and `(J^T J, J^T r)` of the stacked
    /// residuals, in one pass; the cost is infinite where a residual does not exist.
    fn linearize(&self, point: &Vector3<f64>) -> Linearized;
}

/// A cost with its Gauss-Newton normal equations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Linearized {
    pub cost: f64,
    /// `sum |r_i| |u_i|` over the views: a residual `r_i = pixel - u_i` is computed to
    /// about `eps |u_i|`, so the cost is known to about `2 eps` times this.
    pub residual_scale: f64,
    pub hessian: Matrix3<f64>,
    pub gradient: Vector3<f64>,
}

impl Linearized {
    pub const INFINITE: Self = Self {
        cost: f64::INFINITY,
        residual_scale: 0.0,
        hessian: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        gradient: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// The pinhole residuals `pi(K_i (R_i X + t_i)) - u_i` of a point's views.
struct Pinhole<'v, 'c>(&'v [View<'c>]);

impl Reprojection for Pinhole<'_, '_> {
    fn linearize(&self, point: &Vector3<f64>) -> Linearized {
        let mut linearized = Linearized {
            cost: 0.0,
            ..Linearized::INFINITE
        };
        for view in self.0 {
            let k = view.camera.intrinsics();
            let point_in_cam = view.camera.point_in_cam(point);
            let (x, y, z) = (point_in_cam.x, point_in_cam.y, point_in_cam.z);
            if z == 0.0 {
                return Linearized::INFINITE;
            }
            let residual: Vector2<f64> = k.project(&point_in_cam) - view.pixel;
            let projection = Matrix2x3::new(
                k.fx / z,
                k.skew / z,
                -(k.fx * x + k.skew * y) / (z * z),
                0.0,
                k.fy / z,
                -k.fy * y / (z * z),
            );
            let jacobian = projection * view.camera.cam_from_world().rotation;
            linearized.cost += residual.norm_squared();
            linearized.residual_scale += residual.norm() * view.pixel.norm();
            linearized.hessian += jacobian.transpose() * jacobian;
            linearized.gradient += jacobian.transpose() * residual;
        }
        linearized
    }
}

/// N-view L2 triangulation by Levenberg-Marquardt: a local minimum of the sum of squared
/// pixel reprojection errors, reached from a given start (see [`levenberg_marquardt`]).
///
/// # Method
/// Residuals `r_i(X) = pi(K_i (R_i X + t_i)) - u_i` (two per view), Jacobian
/// `J_i = dpi/dx_cam * R_i` in closed form.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., appendix A6.2 (Levenberg-Marquardt)
/// and section 12.5 (N-view optimal triangulation has no closed form; this is a local optimum).
///
/// # Degenerate cases
/// A start with a point in a camera's plane (`z = 0`) has an infinite cost; trial points
/// that reach such a plane are rejected, so the result stays finite.
pub(crate) fn refine_l2(
    views: &[View<'_>],
    start: Vector3<f64>,
    options: &TriangulationOptions,
) -> Estimate {
    levenberg_marquardt(&Pinhole(views), start, options)
}

/// Decrease of the cost, in units of its rounding (`eps` times the cost and times
/// [`Linearized::residual_scale`]), below which a point is stationary.
const STATIONARY: f64 = 8.0 * f64::EPSILON;

/// Levenberg-Marquardt on a point's squared reprojection errors from `start`.
///
/// Each step solves `(J^T J + lambda diag(J^T J)) delta = -J^T r` (Marquardt's scaling,
/// diagonal floored at 1e-12 trace); a step that lowers the cost is accepted and `lambda`
/// shrinks tenfold, otherwise `lambda` grows tenfold. The cost never rises above the
/// start's; a start of infinite cost is returned as is, not converged.
///
/// Converged: an accepted step shorter than `tolerance * max(|X|, 1)`, a step whose
/// predicted decrease (undamped Gauss-Newton model) is below the rounding of the cost
/// (8 eps times the cost plus `sum |r_i| |u_i|`), or no step
/// lowering the cost for `lambda` up to 1e12 (the cost is stationary to rounding). Otherwise, after
/// `max_iterations` trial steps, the last accepted iterate is returned with
/// `converged = false`.
pub(crate) fn levenberg_marquardt(
    residuals: &impl Reprojection,
    start: Vector3<f64>,
    options: &TriangulationOptions,
) -> Estimate {
    levenberg_marquardt_from(residuals, start, residuals.linearize(&start), options)
}

/// [`levenberg_marquardt`] with the start's linearization already computed.
pub(crate) fn levenberg_marquardt_from(
    residuals: &impl Reprojection,
    start: Vector3<f64>,
    linearized_start: Linearized,
    options: &TriangulationOptions,
) -> Estimate {
    let mut point = start;
    let mut current = linearized_start;
    if !current.cost.is_finite() {
        return Estimate {
            point,
            converged: false,
            optimality: None,
        };
    }
    let mut lambda = 1e-3;
    for _ in 0..options.max_iterations {
        let Linearized {
            cost,
            residual_scale,
            hessian,
            gradient,
        } = current;
        if gradient.iter().all(|&g| g == 0.0) {
            return Estimate::converged(point);
        }
        let floor = 1e-12 * hessian.trace();
        let mut damped = hessian;
        for i in 0..3 {
            damped[(i, i)] += lambda * hessian[(i, i)].max(floor);
        }
        let step = damped.cholesky().map(|c| c.solve(&(-gradient)));
        // The decrease the undamped quadratic model predicts for the step: below the
        // rounding of the cost itself, no step can lower it measurably.
        if let Some(s) = step {
            let predicted = -gradient.dot(&s) - 0.5 * s.dot(&(hessian * s));
            if predicted <= STATIONARY * (cost + residual_scale) {
                return Estimate::converged(point);
            }
        }
        let accepted = step.and_then(|s| {
            let trial = point + s;
            let linearized = residuals.linearize(&trial);
            (linearized.cost < cost).then_some((trial, linearized, s))
        });
        match accepted {
            Some((trial, linearized, s)) => {
                point = trial;
                current = linearized;
                lambda = (lambda * 0.1).max(1e-15);
                if s.norm() <= options.tolerance * point.norm().max(1.0) {
                    return Estimate::converged(point);
                }
            }
            None => {
                lambda *= 10.0;
                if lambda > 1e12 {
                    return Estimate::converged(point);
                }
            }
        }
    }
    Estimate {
        point,
        converged: false,
        optimality: None,
    }
}

/// Sum of squared pixel reprojection errors; infinite when the point is in a camera's plane.
pub(crate) fn reprojection_cost(views: &[View<'_>], point: &Vector3<f64>) -> f64 {
    views
        .iter()
        .map(|view| {
            let point_in_cam = view.camera.point_in_cam(point);
            if point_in_cam.z == 0.0 {
                f64::INFINITY
            } else {
                (view.camera.intrinsics().project(&point_in_cam) - view.pixel).norm_squared()
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics};

    #[test]
    fn refinement_from_a_perturbed_start_returns_the_exact_point() {
        let point = Vector3::new(0.2, 0.1, -0.3);
        let cameras: Vec<Camera> = [(-4.0, 0.0), (0.0, -4.0), (4.0, 1.0)]
            .iter()
            .map(|&(x, y)| {
                Camera::look_at(
                    Intrinsics::new(600.0, 610.0, 320.0, 240.0),
                    Vector3::new(x, y, 3.0),
                    Vector3::zeros(),
                    Vector3::z(),
                )
                .unwrap()
            })
            .collect();
        let views: Vec<View<'_>> = cameras
            .iter()
            .map(|c| View::new(c, c.project(&point).unwrap()))
            .collect();
        let estimate = refine_l2(
            &views,
            point + Vector3::new(0.05, -0.03, 0.02),
            &TriangulationOptions::default(),
        );
        assert!(estimate.converged);
        assert!(
            (estimate.point - point).norm() < 1e-10,
            "{}",
            estimate.point
        );
    }

    #[test]
    fn an_iteration_cap_of_zero_reports_not_converged_at_the_start() {
        let camera = Camera::look_at(
            Intrinsics::new(600.0, 600.0, 320.0, 240.0),
            Vector3::new(0.0, -4.0, 0.0),
            Vector3::zeros(),
            Vector3::z(),
        )
        .unwrap();
        let views = [View::new(&camera, Vector2::new(320.0, 240.0)); 3];
        let options = TriangulationOptions {
            max_iterations: 0,
            ..TriangulationOptions::default()
        };
        let start = Vector3::new(0.1, 0.0, 0.0);
        assert_eq!(
            refine_l2(&views, start, &options),
            Estimate {
                point: start,
                converged: false,
                optimality: None,
            }
        );
    }
}
