use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::{Method, Optimality, TriangulationError, TriangulationOptions, View};
use crate::geometry::rotation::angle_between_vectors;

/// The outcome of triangulating one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// In front of every camera with enough parallax.
    Ok,
    /// Triangulated, but behind at least one camera (non-positive depth).
    BehindCamera,
    /// Parallel rays (no position) or a parallax below `min_parallax_deg` (position kept).
    LowParallax,
    /// The geometry admits no solution for this method (e.g. coincident centres); no position.
    Degenerate,
    /// An iterative method hit its iteration cap; the last iterate is reported.
    NotConverged,
    /// A pixel could not be undistorted through its camera's lens model (no convergence,
    /// a fold, a failed round trip, outside the model's valid field); no position.
    UndistortionFailed,
}

/// Residuals of a triangulated point in one view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewDiagnostics {
    /// `|project(X) - pixel|` in pixels; `None` when the point is in the camera's plane.
    pub reprojection_error_px: Option<f64>,
    /// Angle between the observed ray and the ray from the centre to the point, degrees.
    pub angular_error_deg: f64,
    /// `z` of the point in camera coordinates (negative behind the camera).
    pub depth: f64,
}

/// A triangulated point with its status and per-view diagnostics.
///
/// `position` is `None` exactly when the method could not produce a finite point; then
/// `views` is empty and `parallax_deg` is `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    pub position: Option<Vector3<f64>>,
    pub status: Status,
    pub views: Vec<ViewDiagnostics>,
    pub parallax_deg: Option<f64>,
    /// First-order covariance of `position` (world units squared), when
    /// `options.covariance` is set and it exists.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Matrix3<f64>>,
    /// How the point is known to be optimal, for the methods that report it (`linf`,
    /// `angular-linf` beyond two views, `l2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimality: Option<Optimality>,
}

/// Triangulates one point and computes its diagnostics.
///
/// # Errors
/// Only input errors ([`TriangulationError::WrongViewCount`],
/// [`TriangulationError::NonFiniteInput`]); geometric failures become a [`Status`].
pub fn triangulate_point(
    method: Method,
    views: &[View<'_>],
    options: &TriangulationOptions,
) -> Result<PointResult, TriangulationError> {
    Ok(match solve(method, views, options)? {
        Outcome::Positioned(solved) => {
            let mut result = diagnose(views, &solved.point, options);
            result.status = solved.status(result.status);
            result.optimality = solved.optimality;
            result.covariance = solved.covariance;
            result
        }
        Outcome::Failed(status) => failed(status),
    })
}

/// What a method gives for one point, before the per-view diagnostics.
pub(crate) enum Outcome {
    Positioned(Solved),
    /// No finite point: parallel rays or degenerate geometry.
    Failed(Status),
}

/// A point a method found, with what the diagnostics do not compute.
pub(crate) struct Solved {
    pub point: Vector3<f64>,
    pub converged: bool,
    pub optimality: Option<Optimality>,
    pub covariance: Option<Matrix3<f64>>,
}

impl Solved {
    /// The point's status given the one its diagnostics give: `not_converged` overrides.
    pub fn status(&self, diagnosed: Status) -> Status {
        if self.converged {
            diagnosed
        } else {
            Status::NotConverged
        }
    }
}

/// Runs `method` on one point, with its covariance when `options.covariance` asks for it;
/// the errors of [`triangulate_point`].
pub(crate) fn solve(
    method: Method,
    views: &[View<'_>],
    options: &TriangulationOptions,
) -> Result<Outcome, TriangulationError> {
    match method.triangulate(views, options) {
        Ok(estimate) => {
            let covariance = if options.covariance {
                super::covariance::optional_point_covariance(
                    method,
                    views,
                    options,
                    &estimate.point,
                )?
            } else {
                None
            };
            Ok(Outcome::Positioned(Solved {
                point: estimate.point,
                converged: estimate.converged,
                optimality: estimate.optimality,
                covariance,
            }))
        }
        Err(TriangulationError::ParallelRays) => Ok(Outcome::Failed(Status::LowParallax)),
        Err(TriangulationError::Degenerate { .. }) => Ok(Outcome::Failed(Status::Degenerate)),
        Err(error) => Err(error),
    }
}

fn failed(status: Status) -> PointResult {
    PointResult {
        position: None,
        status,
        views: Vec::new(),
        parallax_deg: None,
        covariance: None,
        optimality: None,
    }
}

/// Diagnostics of a given point against its views: residuals, depths, parallax, status
/// (`behind_camera` before `low_parallax` before `ok`).
pub fn diagnose(
    views: &[View<'_>],
    point: &Vector3<f64>,
    options: &TriangulationOptions,
) -> PointResult {
    let diagnostics: Vec<ViewDiagnostics> = views
        .iter()
        .map(|view| view_diagnostics(view, point))
        .collect();
    let parallax = parallax_deg(views, point);
    PointResult {
        position: Some(*point),
        status: diagnosed_status(diagnostics.iter().map(|d| d.depth), parallax, options),
        views: diagnostics,
        parallax_deg: Some(parallax),
        covariance: None,
        optimality: None,
    }
}

/// The residuals and depth of `point` in one view.
#[inline]
pub(crate) fn view_diagnostics(view: &View<'_>, point: &Vector3<f64>) -> ViewDiagnostics {
    let point_in_cam = view.camera.point_in_cam(point);
    let reprojection_error_px = (point_in_cam.z != 0.0)
        .then(|| (view.camera.intrinsics().project(&point_in_cam) - view.pixel).norm());
    let observed = view.camera.bearing_in_cam(&view.pixel);
    ViewDiagnostics {
        reprojection_error_px,
        angular_error_deg: angle_between_vectors(&observed, &point_in_cam).to_degrees(),
        depth: point_in_cam.z,
    }
}

/// The status of a point from its depths and parallax: `behind_camera` before
/// `low_parallax` before `ok`.
pub(crate) fn diagnosed_status(
    mut depths: impl Iterator<Item = f64>,
    parallax: f64,
    options: &TriangulationOptions,
) -> Status {
    if depths.any(|depth| !(depth > 0.0)) {
        Status::BehindCamera
    } else if !(parallax >= options.min_parallax_deg) {
        Status::LowParallax
    } else {
        Status::Ok
    }
}

/// Parallax: the largest angle, in degrees, between the rays from two camera centres to the
/// point (COLMAP's triangulation angle, maximised over the pairs of views).
pub fn parallax_deg(views: &[View<'_>], point: &Vector3<f64>) -> f64 {
    // The rays are recomputed per pair (three subtractions) rather than collected: no
    // allocation per point.
    let ray = |view: &View<'_>| point - view.camera.center();
    let mut largest: f64 = 0.0;
    for (i, first) in views.iter().enumerate() {
        let a = ray(first);
        for second in &views[i + 1..] {
            largest = largest.max(angle_between_vectors(&a, &ray(second)));
        }
    }
    largest.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics, Pose};
    use nalgebra::{Matrix3, Vector2};

    fn identity_camera(center: Vector3<f64>) -> Camera {
        Camera::new(
            Intrinsics::new(100.0, 100.0, 50.0, 50.0),
            Pose::from_center(Matrix3::identity(), center),
        )
        .unwrap()
    }

    #[test]
    fn parallax_matches_colmaps_fixture() {
        // COLMAP triangulation_test.cc: point (0, 0, 100), centres (0, 0, 0) and (0, 1, 0)
        // have a triangulation angle of 0.009999666687 rad.
        let (c0, c1) = (
            identity_camera(Vector3::zeros()),
            identity_camera(Vector3::y()),
        );
        let views = [
            View::new(&c0, Vector2::zeros()),
            View::new(&c1, Vector2::zeros()),
        ];
        let angle = parallax_deg(&views, &Vector3::new(0.0, 0.0, 100.0)).to_radians();
        assert!((angle - 0.009999666687).abs() < 1e-12, "{angle}");
    }

    #[test]
    fn exact_point_has_zero_residuals_and_behind_point_is_flagged() {
        let (c0, c1) = (
            identity_camera(Vector3::zeros()),
            identity_camera(Vector3::x()),
        );
        let point = Vector3::new(0.2, -0.3, 4.0);
        let views = [
            View::new(&c0, c0.project(&point).unwrap()),
            View::new(&c1, c1.project(&point).unwrap()),
        ];
        let options = TriangulationOptions::default();
        let result = triangulate_point(Method::Midpoint, &views, &options).unwrap();
        assert_eq!(result.status, Status::Ok);
        for view in &result.views {
            assert!(view.reprojection_error_px.unwrap() < 1e-9 && view.angular_error_deg < 1e-9);
        }
        let behind = diagnose(&views, &Vector3::new(0.0, 0.0, -4.0), &options);
        assert_eq!(behind.status, Status::BehindCamera);
    }

    #[test]
    fn parallel_rays_give_low_parallax_without_position() {
        let (c0, c1) = (
            identity_camera(Vector3::zeros()),
            identity_camera(Vector3::x()),
        );
        let pixel = Vector2::new(50.0, 50.0);
        let views = [View::new(&c0, pixel), View::new(&c1, pixel)];
        let result =
            triangulate_point(Method::Midpoint, &views, &TriangulationOptions::default()).unwrap();
        assert_eq!(
            (result.status, result.position),
            (Status::LowParallax, None)
        );
    }

    #[test]
    fn wrong_view_count_and_non_finite_pixels_are_errors() {
        let c0 = identity_camera(Vector3::zeros());
        let options = TriangulationOptions::default();
        let one = [View::new(&c0, Vector2::zeros())];
        let err = triangulate_point(Method::Midpoint, &one, &options).unwrap_err();
        assert_eq!(
            err.to_string(),
            "method midpoint takes 2 or more views, got 1"
        );
        let nan = [
            View::new(&c0, Vector2::zeros()),
            View::new(&c0, Vector2::new(f64::NAN, 0.0)),
        ];
        assert_eq!(
            triangulate_point(Method::Midpoint, &nan, &options),
            Err(TriangulationError::NonFiniteInput { view: 1 })
        );
    }
}
