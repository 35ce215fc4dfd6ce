//! Triangulation through lens models: every method triangulates the undistorted rays, the
//! diagnostics are those of the distorted image, and `l2` is refined on the true model.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::batch::{BatchUncertainty, Track, attach_uncertainty, map_each};
use super::covariance::optional_point_covariance;
use super::l2_n_view::{Reprojection, levenberg_marquardt};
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
            });
        }
        attach_uncertainty(uncertainty, index, track, &mut buffer.views);
        if covariances_needed {
            carry_pixel_covariances(buffer);
        }
        let mut result = triangulate_point(method, &buffer.views, options)?;
        if buffer
            .observed
            .iter()
            .all(|(camera, _)| camera.is_pinhole())
        {
            return Ok(result);
        }
        if method == Method::L2
            && let Some(start) = result.position
        {
            result = refine_on_the_lens(method, buffer, start, result, options)?;
        }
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

/// The `l2` result moved to the least squared reprojection error in the distorted image,
/// with its diagnostics (and covariance) recomputed there; the pinhole result when its
/// point has no pixel in some view.
fn refine_on_the_lens(
    method: Method,
    buffer: &Buffer<'_>,
    start: Vector3<f64>,
    pinhole: PointResult,
    options: &TriangulationOptions,
) -> Result<PointResult, TriangulationError> {
    let residuals = Distorted(&buffer.observed);
    if !residuals.cost(&start).is_finite() {
        return Ok(pinhole);
    }
    let estimate = levenberg_marquardt(&residuals, start, options);
    let mut result = diagnose(&buffer.views, &estimate.point, options);
    if !estimate.converged || pinhole.status == Status::NotConverged {
        result.status = Status::NotConverged;
    }
    if options.covariance {
        result.covariance =
            optional_point_covariance(method, &buffer.views, options, &estimate.point)?;
    }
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
    fn cost(&self, point: &Vector3<f64>) -> f64 {
        self.0
            .iter()
            .map(|(camera, observed)| match camera.project(point) {
                Ok(pixel) => (pixel - observed).norm_squared(),
                Err(_) => f64::INFINITY,
            })
            .sum()
    }

    fn normal_equations(&self, point: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        let mut hessian = Matrix3::zeros();
        let mut gradient = Vector3::zeros();
        for (camera, observed) in self.0 {
            let pinhole = camera.pinhole();
            let Ok((pixel, jacobian)) = camera
                .model()
                .img_from_cam_with_jacobian(&pinhole.point_in_cam(point))
            else {
                continue;
            };
            let jacobian = jacobian * pinhole.cam_from_world().rotation;
            hessian += jacobian.transpose() * jacobian;
            gradient += jacobian.transpose() * (pixel - observed);
        }
        (hessian, gradient)
    }
}
