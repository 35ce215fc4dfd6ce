//! The result document of a reconstruction job, built from [`crate::sfm::Reconstruction`].

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::adjustment_result::AdjustmentDto;
use super::method::MethodId;
use super::reconstruction::ReconstructionRequest;
use super::reconstruction_evaluation::{
    CameraErrorDto, EstimatedCameraDto, PointEvaluationDto, array, rows,
};
use super::triangulate::{PointResultDto, SummaryDto};
use crate::sfm::{MethodResult, PairEdge, Reconstruction};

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
    /// With `options.bundle_adjustment` only: the cameras and these points refined together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adjustment: Option<AdjustmentDto>,
    /// With `options.bundle_adjustment` only, when the adjustment could not run: why.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adjustment_error: Option<String>,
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
            .map(|(estimated, dto)| EstimatedCameraDto::new(estimated, dto.id.clone()))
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
    let evaluation = result.evaluation.as_ref().map(PointEvaluationDto::from);
    ReconstructionMethodDto {
        method: MethodId(result.method),
        points,
        summary,
        adjustment: result
            .adjustment
            .as_ref()
            .map(|a| AdjustmentDto::new(a, evaluation.clone(), request)),
        adjustment_error: result.adjustment_error,
        evaluation,
        evaluation_error: result.evaluation_error,
    }
}
