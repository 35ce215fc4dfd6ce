//! The parts of a reconstruction's result shared by the pipeline's output and its bundle
//! adjustment: estimated cameras, point evaluations against ground truth, camera errors.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::camera::IntrinsicsDto;
use crate::geometry::alignment::{ErrorStats, Similarity};
use crate::sfm::{CameraError, EstimatedCamera, PointEvaluation};

pub(super) fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

pub(super) fn array(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// An estimated camera: the given intrinsics and the estimated `cam_from_world` pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EstimatedCameraDto {
    /// The request's camera id, when it had one.
    pub id: Option<String>,
    /// The `K` the pipeline used: the given intrinsics, or the pinhole part of the given
    /// lens model (whose undistorted image the reprojection errors are measured in).
    pub intrinsics: IntrinsicsDto,
    /// `cam_from_world` rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// `x_cam = R X + t`.
    pub translation: [f64; 3],
    /// Camera centre `c = -R^T t`.
    pub center: [f64; 3],
}

impl EstimatedCameraDto {
    /// The document of `estimated`, named `id`.
    pub fn new(estimated: &EstimatedCamera, id: Option<String>) -> Self {
        let pose = &estimated.cam_from_world;
        Self {
            id,
            intrinsics: estimated.intrinsics.into(),
            rotation: rows(&pose.rotation),
            translation: array(&pose.translation),
            center: array(&pose.center()),
        }
    }
}

/// The similarity `truth ~ scale R x + t` that best maps the estimated points onto the
/// ground-truth points (least squares, Umeyama).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimilarityDto {
    pub scale: f64,
    /// Row-major.
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

impl From<&Similarity> for SimilarityDto {
    fn from(s: &Similarity) -> Self {
        Self {
            scale: s.scale,
            rotation: rows(&s.rotation),
            translation: array(&s.translation),
        }
    }
}

/// Mean, median, population standard deviation, minimum and maximum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ErrorStatsDto {
    pub count: usize,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl From<&ErrorStats> for ErrorStatsDto {
    fn from(s: &ErrorStats) -> Self {
        Self {
            count: s.count,
            mean: s.mean,
            median: s.median,
            std: s.std,
            min: s.min,
            max: s.max,
        }
    }
}

/// A method's points against the ground-truth points, after similarity alignment; errors
/// in the units of the ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PointEvaluationDto {
    pub alignment: SimilarityDto,
    /// Per track: `|s R x + t - truth|`, null where the method gave no point.
    pub errors: Vec<Option<f64>>,
    /// Over the tracks with a point.
    pub stats: ErrorStatsDto,
}

impl From<&PointEvaluation> for PointEvaluationDto {
    fn from(e: &PointEvaluation) -> Self {
        Self {
            alignment: (&e.alignment).into(),
            errors: e.errors.clone(),
            stats: (&e.stats).into(),
        }
    }
}

/// Errors of camera `camera` relative to camera 0, against the ground-truth poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CameraErrorDto {
    pub camera: usize,
    /// Angle of `R_0i_est^T R_0i_true` with `R_0i = R_i R_0^T`, degrees.
    pub rotation_error_deg: f64,
    /// Angle between the estimated and true relative translations, degrees.
    pub translation_direction_error_deg: f64,
}

impl From<&CameraError> for CameraErrorDto {
    fn from(e: &CameraError) -> Self {
        Self {
            camera: e.camera,
            rotation_error_deg: e.rotation_error_deg,
            translation_direction_error_deg: e.translation_direction_error_deg,
        }
    }
}
