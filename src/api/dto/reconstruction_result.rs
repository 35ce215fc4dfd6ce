//! The result document of a reconstruction job, built from [`crate::sfm::Reconstruction`].

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::camera::IntrinsicsDto;
use super::method::MethodId;
use super::reconstruction::ReconstructionRequest;
use super::triangulate::{PointResultDto, SummaryDto};
use crate::geometry::alignment::{ErrorStats, Similarity};
use crate::sfm::{CameraError, MethodResult, PairEdge, PointEvaluation, Reconstruction};

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn array(v: &Vector3<f64>) -> [f64; 3] {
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

/// A camera pair whose relative pose was estimated (an edge of the viewing graph).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PairDto {
    pub first: usize,
    pub second: usize,
    /// Tracks seen by both cameras.
    pub shared_tracks: usize,
    /// Shared tracks within the Sampson threshold and in front of both cameras.
    pub inliers: usize,
    /// RANSAC samples drawn (0 with `all_points`).
    pub iterations: usize,
    /// `cam_second_from_cam_first` rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Unit translation of the relative pose.
    pub translation: [f64; 3],
}

impl From<&PairEdge> for PairDto {
    fn from(edge: &PairEdge) -> Self {
        Self {
            first: edge.first,
            second: edge.second,
            shared_tracks: edge.tracks.len(),
            inliers: edge.estimate.inlier_count,
            iterations: edge.estimate.iterations,
            rotation: rows(&edge.estimate.pose.rotation),
            translation: array(&edge.estimate.pose.translation),
        }
    }
}

/// A camera pair left out of the viewing graph, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SkippedPairDto {
    pub first: usize,
    pub second: usize,
    pub reason: String,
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

/// The points of one triangulation method on the estimated cameras.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReconstructionMethodDto {
    pub method: MethodId,
    /// One per track, in request order, in the reconstruction's frame.
    pub points: Vec<PointResultDto>,
    pub summary: SummaryDto,
    /// With ground-truth points; null otherwise or when it could not be computed.
    pub evaluation: Option<PointEvaluationDto>,
    /// Why `evaluation` is null although ground-truth points were given.
    pub evaluation_error: Option<String>,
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

/// The result of a reconstruction job. Gauge: camera 0 is `[I | 0]`; with two cameras the
/// baseline has unit length, with more the centres have the scale of the translation
/// averaging. Use the evaluation's `alignment` to bring the points into the truth's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "cameras": [
        {"id": "a", "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0, "skew": 0.0},
         "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
         "translation": [0.0, 0.0, 0.0], "center": [0.0, 0.0, 0.0]},
        {"id": "b", "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0, "skew": 0.0},
         "rotation": [[0.995, 0.0, -0.0998], [0.0, 1.0, 0.0], [0.0998, 0.0, 0.995]],
         "translation": [-1.0, 0.0, 0.0], "center": [0.995, 0.0, -0.0998]}
    ],
    "pairs": [{"first": 0, "second": 1, "shared_tracks": 40, "inliers": 40, "iterations": 12,
               "rotation": [[0.995, 0.0, -0.0998], [0.0, 1.0, 0.0], [0.0998, 0.0, 0.995]],
               "translation": [-1.0, 0.0, 0.0]}],
    "skipped_pairs": [],
    "results": [{"method": "midpoint", "points": [{
        "id": "t0", "position": [0.02, -0.04, 2.1], "status": "ok",
        "reprojection_errors_px": [0.31, 0.29], "angular_errors_deg": [0.035, 0.033],
        "depths": [2.1, 2.2], "parallax_deg": 26.4}],
        "summary": {"points": 1, "ok": 1, "behind_camera": 0, "low_parallax": 0,
                    "degenerate": 0, "not_converged": 0, "undistortion_failed": 0,
                    "mean_reprojection_error_px": 0.3, "max_reprojection_error_px": 0.31},
        "evaluation": {"alignment": {"scale": 4.8,
                        "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                        "translation": [0.0, 0.0, -10.0]},
                       "errors": [0.004],
                       "stats": {"count": 1, "mean": 0.004, "median": 0.004, "std": 0.0,
                                 "min": 0.004, "max": 0.004}},
        "evaluation_error": null}],
    "camera_errors": [{"camera": 1, "rotation_error_deg": 0.02, "translation_direction_error_deg": 0.3}]
}))]
pub struct ReconstructionResultDto {
    /// In request order.
    pub cameras: Vec<EstimatedCameraDto>,
    /// The estimated pairs (edges of the viewing graph).
    pub pairs: Vec<PairDto>,
    /// Pairs left out (too few shared tracks, no solution).
    pub skipped_pairs: Vec<SkippedPairDto>,
    /// One per requested method, in request order.
    pub results: Vec<ReconstructionMethodDto>,
    /// With ground-truth cameras: errors of cameras 1.. relative to camera 0.
    pub camera_errors: Option<Vec<CameraErrorDto>>,
}

impl ReconstructionResultDto {
    /// The document of `reconstruction`, with the ids of `request`'s cameras and tracks.
    pub fn new(reconstruction: Reconstruction, request: &ReconstructionRequest) -> Self {
        let cameras = reconstruction
            .cameras
            .iter()
            .zip(&request.cameras)
            .map(|(estimated, dto)| {
                let pose = &estimated.cam_from_world;
                EstimatedCameraDto {
                    id: dto.id.clone(),
                    intrinsics: estimated.intrinsics.into(),
                    rotation: rows(&pose.rotation),
                    translation: array(&pose.translation),
                    center: array(&pose.center()),
                }
            })
            .collect();
        let results = reconstruction
            .methods
            .into_iter()
            .map(|m| method_dto(m, request))
            .collect();
        Self {
            cameras,
            pairs: reconstruction.pairs.iter().map(PairDto::from).collect(),
            skipped_pairs: reconstruction
                .skipped_pairs
                .iter()
                .map(|s| SkippedPairDto {
                    first: s.first,
                    second: s.second,
                    reason: s.reason.clone(),
                })
                .collect(),
            results,
            camera_errors: reconstruction
                .camera_errors
                .as_ref()
                .map(|errors| errors.iter().map(CameraErrorDto::from).collect()),
        }
    }
}

fn method_dto(result: MethodResult, request: &ReconstructionRequest) -> ReconstructionMethodDto {
    let points: Vec<PointResultDto> = result
        .points
        .into_iter()
        .zip(&request.tracks)
        .map(|(point, track)| PointResultDto::new(track.id.clone(), point))
        .collect();
    let summary = SummaryDto::of(&points);
    ReconstructionMethodDto {
        method: MethodId(result.method),
        points,
        summary,
        evaluation: result.evaluation.as_ref().map(PointEvaluationDto::from),
        evaluation_error: result.evaluation_error.clone(),
    }
}
