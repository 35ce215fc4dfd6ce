use nalgebra::{Matrix2, Matrix3, Matrix3x2, SMatrix, Vector3};

use super::noise::{DEFAULT_PIXEL_SIGMA, validate_covariance};
use super::uncertainty::fisher_covariance;
use super::{Method, TriangulationError, TriangulationOptions, View};
use crate::geometry::rotation::exp;
use crate::geometry::{Camera, Pose};

/// Central-difference steps: pixels (px), rotation vector (rad), centre (relative to
/// `max(1, |c|)`). Their truncation errors are ~(h / scale)^2 and their rounding errors
/// ~1e-16 / h, both far below the first-order model's own error.
const PIXEL_STEP: f64 = 1e-3;
const ROTATION_STEP: f64 = 1e-6;
const CENTRE_STEP: f64 = 1e-6;

/// First-order covariance of the point any method returns, given the views' uncertainties.
///
/// # Method
/// `Sigma_X = sum_i J_i Sigma_i J_i^T` over the views, where `J_i` (3x8) is the derivative
/// of the method's output with respect to view `i`'s pixel, the rotation vector `w` and
/// the centre `n` of its pose perturbation (`R exp([w]x)`, `c + n`, the convention of
/// [`View::pose_covariance`]), by central differences, and `Sigma_i` is the block-diagonal
/// input covariance (the pixel covariance, default 1 px isotropic, and the pose
/// covariance, default none, i.e. the pose is exact). Views are independent. The
/// `uncertainty` method returns its inverse Fisher information instead
/// ([`fisher_covariance`]), which the propagation reproduces to first order.
///
/// # Reference
/// docs/uncertainty.md; Hartley & Zisserman, 2nd ed., 5.2 (forward propagation).
///
/// # Degenerate cases
/// Invalid covariances ([`TriangulationError::InvalidUncertainty`]); a method that fails
/// on a perturbed input (its output is not differentiable there) gives its error.
pub fn point_covariance(
    method: Method,
    views: &[View<'_>],
    options: &TriangulationOptions,
    point: &Vector3<f64>,
) -> Result<Matrix3<f64>, TriangulationError> {
    match method {
        Method::Uncertainty => fisher_covariance(views, point),
        _ => propagated_covariance(method, views, options),
    }
}

/// [`point_covariance`] by numerical propagation, for every method (the `uncertainty`
/// method included).
pub fn propagated_covariance(
    method: Method,
    views: &[View<'_>],
    options: &TriangulationOptions,
) -> Result<Matrix3<f64>, TriangulationError> {
    let mut covariance = Matrix3::zeros();
    let mut perturbed = views.to_vec();
    for (i, view) in views.iter().enumerate() {
        let pixel_covariance = view
            .pixel_covariance
            .unwrap_or_else(|| Matrix2::identity() * DEFAULT_PIXEL_SIGMA.powi(2));
        validate_covariance(&pixel_covariance, i, "pixel_covariance")?;
        let mut pixel_jacobian = Matrix3x2::zeros();
        for k in 0..2 {
            let mut output = |sign: f64| {
                let mut pixel = view.pixel;
                pixel[k] += sign * PIXEL_STEP;
                perturbed[i] = View { pixel, ..*view };
                let point = method.triangulate(&perturbed, options).map(|e| e.point);
                perturbed[i] = *view;
                point
            };
            pixel_jacobian.set_column(k, &((output(1.0)? - output(-1.0)?) / (2.0 * PIXEL_STEP)));
        }
        covariance += pixel_jacobian * pixel_covariance * pixel_jacobian.transpose();

        let Some(pose_covariance) = view.pose_covariance else {
            continue;
        };
        validate_covariance(&pose_covariance, i, "pose_covariance")?;
        let camera = view.camera;
        let centre_step = CENTRE_STEP * camera.center().norm().max(1.0);
        let mut pose_jacobian = SMatrix::<f64, 3, 6>::zeros();
        for k in 0..6 {
            let step = if k < 3 { ROTATION_STEP } else { centre_step };
            let output = |sign: f64| {
                let mut delta = Vector3::zeros();
                delta[k % 3] = sign * step;
                let (w, n) = if k < 3 {
                    (delta, Vector3::zeros())
                } else {
                    (Vector3::zeros(), delta)
                };
                let moved = perturb(camera, &w, &n)?;
                let views_moved: Vec<View<'_>> = views
                    .iter()
                    .enumerate()
                    .map(|(j, v)| {
                        if j == i {
                            View {
                                camera: &moved,
                                ..*v
                            }
                        } else {
                            *v
                        }
                    })
                    .collect();
                method.triangulate(&views_moved, options).map(|e| e.point)
            };
            pose_jacobian.set_column(k, &((output(1.0)? - output(-1.0)?) / (2.0 * step)));
        }
        covariance += pose_jacobian * pose_covariance * pose_jacobian.transpose();
    }
    Ok(covariance)
}

/// The camera with its pose perturbed: `R exp([w]x)`, centre `c + n`.
pub(crate) fn perturb(
    camera: &Camera,
    w: &Vector3<f64>,
    n: &Vector3<f64>,
) -> Result<Camera, TriangulationError> {
    Camera::new(
        *camera.intrinsics(),
        Pose::from_center(
            camera.cam_from_world().rotation * exp(w),
            camera.center() + n,
        ),
    )
    .map_err(|_| TriangulationError::Degenerate {
        reason: "a perturbed camera is not valid",
    })
}

/// The covariance `triangulate_point` attaches when `options.covariance` is set: input
/// errors propagate, a point whose covariance does not exist (parallel rays, a method
/// failing under perturbation) gets `None`.
pub(crate) fn optional_point_covariance(
    method: Method,
    views: &[View<'_>],
    options: &TriangulationOptions,
    point: &Vector3<f64>,
) -> Result<Option<Matrix3<f64>>, TriangulationError> {
    match point_covariance(method, views, options, point) {
        Ok(covariance) if covariance.iter().all(|x| x.is_finite()) => Ok(Some(covariance)),
        Ok(_) | Err(TriangulationError::ParallelRays | TriangulationError::Degenerate { .. }) => {
            Ok(None)
        }
        Err(error) => Err(error),
    }
}
