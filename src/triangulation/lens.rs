//! Triangulation through lens models: every method triangulates the undistorted rays, the
//! diagnostics are those of the distorted image, and `l2` is refined on the true model.

use nalgebra::{Matrix2, Vector2, Vector3};

use super::batch::{BatchUncertainty, Track, attach_uncertainty, map_each};
use super::covariance::optional_point_covariance;
use super::l2_n_view::{Linearized, Reprojection, levenberg_marquardt_from};
use super::noise::DEFAULT_PIXEL_SIGMA;
use super::triangulator::finite_pixel;
use super::{
    Method, PointResult, Status, TriangulationError, TriangulationOptions, View, diagnose,
    triangulate_point,
};
use crate::geometry::LensCamera;

/// The buffers of one worker: the undistorted views and the observed (distorted) pixels.
#[derive(Default)]
struct Buffer<'c> {
    views: Vec<View<'c>>,
    observed: Vec<(&'c LensCamera, Vector2<f64>)>,
}

/// [`super::triangulate_tracks_with_uncertainty`] for cameras with lens models.
///
/// Per track: every pixel is undistorted into the pinhole image of its camera's `K`
/// ([`LensCamera::undistort_pixel`]); a pixel that cannot be (no convergence, a fold, a
/// failed round trip, outside the valid field, 90 degrees or more off axis) makes the
/// point's status [`Status::UndistortionFailed`], without a position. The method
/// triangulates the undistorted views; pixel covariances are carried into the pinhole
/// image to first order. `l2` then minimises the squared reprojection errors in the
/// distorted image by Levenberg-Marquardt on the true model, from the pinhole optimum.
/// Reprojection errors are those of the distorted image (`None` where the point has no
/// pixel in it); angular errors, depths and parallax do not depend on the lens.
///
/// With every camera pinhole the results are those of the pinhole path, bit for bit.
///
/// # Errors
/// Per track, the input errors of [`triangulate_point`] and
/// [`TriangulationError::UnknownCamera`].
pub fn triangulate_tracks_through_lenses(
    cameras: &[LensCamera],
    tracks: &[Track],
    uncertainty: &BatchUncertainty<'_>,
    method: Method,
    options: &TriangulationOptions,
) -> Vec<Result<PointResult, TriangulationError>> {
    let covariances_needed = method == Method::Uncertainty || options.covariance;
    map_each(tracks, |buffer: &mut Buffer<'_>, (index, track)| {
        let undistorted = collect(cameras, track, buffer)?;
        let expected = method.info().views;
        if !expected.accepts(buffer.views.len()) {
            return Err(TriangulationError::WrongViewCount {
                method,
                expected,
                got: buffer.views.len(),
            });
        }
        if !undistorted {
            return Ok(PointResult {
                position: None,
                status: Status::UndistortionFailed,
                views: Vec::new(),
                parallax_deg: None,
                covariance: None,
                optimality: None,
            });
        }
        attach_uncertainty(uncertainty, index, track, &mut buffer.views);
        if covariances_needed {
            carry_pixel_covariances(buffer);
        }
        if method == Method::L2
            && buffer
                .observed
                .iter()
                .any(|(camera, _)| !camera.is_pinhole())
        {
            return l2_on_the_lens(buffer, options);
        }
        let mut result = triangulate_point(method, &buffer.views, options)?;
        distorted_reprojection_errors(buffer, &mut result);
        Ok(result)
    })
}

/// Fills the buffer with track's views; `false` when a pixel could not be undistorted.
fn collect<'c>(
    cameras: &'c [LensCamera],
    track: &Track,
    buffer: &mut Buffer<'c>,
) -> Result<bool, TriangulationError> {
    buffer.views.clear();
    buffer.observed.clear();
    let mut undistorted = true;
    for (view, observation) in track.observations.iter().enumerate() {
        let camera = cameras
            .get(observation.camera)
            .ok_or(TriangulationError::UnknownCamera {
                view,
                camera: observation.camera,
                cameras: cameras.len(),
            })?;
        if !finite_pixel(&observation.pixel) {
            return Err(TriangulationError::NonFiniteInput { view });
        }
        let pixel = camera
            .undistort_pixel(&observation.pixel)
            .unwrap_or_else(|_| {
                undistorted = false;
                observation.pixel
            });
        buffer.views.push(View::new(camera.pinhole(), pixel));
        buffer.observed.push((camera, observation.pixel));
    }
    Ok(undistorted)
}

/// Replaces each view's pixel covariance (given or the default) by its first-order image
/// in the pinhole image, `A S A^T` with `A = d undistorted / d distorted`.
fn carry_pixel_covariances(buffer: &mut Buffer<'_>) {
    let default = Matrix2::identity() * DEFAULT_PIXEL_SIGMA.powi(2);
    for (view, (camera, _)) in buffer.views.iter_mut().zip(&buffer.observed) {
        if camera.is_pinhole() {
            continue;
        }
        if let Some(a) = camera.undistortion_jacobian(&view.pixel) {
            let covariance = view.pixel_covariance.unwrap_or(default);
            view.pixel_covariance = Some(a * covariance * a.transpose());
        }
    }
}

/// `l2` through lenses: the pinhole optimum of the undistorted views, moved to the least
/// squared reprojection error in the distorted images, with its diagnostics (and
/// covariance) there. Failures of the pinhole start, and a start without a pixel in some
/// view, give the pinhole result.
fn l2_on_the_lens(
    buffer: &Buffer<'_>,
    options: &TriangulationOptions,
) -> Result<PointResult, TriangulationError> {
    let method = Method::L2;
    let residuals = Distorted(&buffer.observed);
    let start = match method.triangulate(&buffer.views, options) {
        Ok(start) => Some(start).zip(Some(residuals.linearize(&start.point))),
        Err(TriangulationError::ParallelRays | TriangulationError::Degenerate { .. }) => None,
        Err(error) => return Err(error),
    };
    let Some((start, linearized)) = start.filter(|(_, l)| l.cost.is_finite()) else {
        let mut result = triangulate_point(method, &buffer.views, options)?;
        distorted_reprojection_errors(buffer, &mut result);
        return Ok(result);
    };
    let estimate = levenberg_marquardt_from(&residuals, start.point, linearized, options);
    let mut result = diagnose(&buffer.views, &estimate.point, options);
    if !(estimate.converged && start.converged) {
        result.status = Status::NotConverged;
    }
    if options.covariance {
        result.covariance =
            optional_point_covariance(method, &buffer.views, options, &estimate.point)?;
    }
    distorted_reprojection_errors(buffer, &mut result);
    Ok(result)
}

/// Sets each view's reprojection error to the distance, in the distorted image, between
/// the observed pixel and the model's pixel of the point.
fn distorted_reprojection_errors(buffer: &Buffer<'_>, result: &mut PointResult) {
    let Some(point) = result.position else {
        return;
    };
    for (diagnostics, (camera, observed)) in result.views.iter_mut().zip(&buffer.observed) {
        diagnostics.reprojection_error_px = camera
            .project(&point)
            .ok()
            .map(|pixel| (pixel - observed).norm());
    }
}

/// The residuals `model_i(R_i X + t_i) - u_i` in the distorted images.
struct Distorted<'b, 'c>(&'b [(&'c LensCamera, Vector2<f64>)]);

impl Reprojection for Distorted<'_, '_> {
    fn linearize(&self, point: &Vector3<f64>) -> Linearized {
        let mut linearized = Linearized {
            cost: 0.0,
            ..Linearized::INFINITE
        };
        for (camera, observed) in self.0 {
            let pinhole = camera.pinhole();
            let Ok((pixel, jacobian)) = camera
                .model()
                .img_from_cam_with_jacobian(&pinhole.point_in_cam(point))
            else {
                return Linearized::INFINITE;
            };
            let residual = pixel - observed;
            let jacobian = jacobian * pinhole.cam_from_world().rotation;
            linearized.cost += residual.norm_squared();
            linearized.residual_scale += residual.norm() * observed.norm();
            linearized.hessian += jacobian.transpose() * jacobian;
            linearized.gradient += jacobian.transpose() * residual;
        }
        linearized
    }
}
