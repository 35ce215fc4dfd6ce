//! The bundle adjustment part of a reconstruction method's result, built from
//! [`crate::sfm::AdjustedMethod`].

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::reconstruction::ReconstructionRequest;
use super::reconstruction_evaluation::{
    CameraErrorDto, EstimatedCameraDto, PointEvaluationDto, array, rows,
};
use crate::sfm::AdjustedMethod;
use crate::sfm::bundle_adjustment::{BundleAdjustmentReport, Termination};

/// Why the adjustment stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TerminationDto {
    /// A step lowered the cost by a relative amount below the tolerance (or the cost is 0
    /// in rounding).
    ConvergedCost,
    /// A step was negligible against the parameters.
    ConvergedStep,
    /// The gradient is orthogonal to the residuals within the tolerance.
    ConvergedGradient,
    /// `max_iterations` linear solves.
    MaxIterations,
    /// The damping grew past its bound without a step that lowers the cost.
    NoProgress,
}

impl From<Termination> for TerminationDto {
    fn from(t: Termination) -> Self {
        match t {
            Termination::ConvergedCost => Self::ConvergedCost,
            Termination::ConvergedStep => Self::ConvergedStep,
            Termination::ConvergedGradient => Self::ConvergedGradient,
            Termination::MaxIterations => Self::MaxIterations,
            Termination::NoProgress => Self::NoProgress,
        }
    }
}

/// What the adjustment did. Costs: the sum over observations of the loss of the squared
/// reprojection error in the pinhole image (px^2; the plain sum of squares with `squared`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BundleAdjustmentReportDto {
    /// Linear solves, accepted or not.
    pub iterations: usize,
    pub initial_cost: f64,
    pub final_cost: f64,
    pub termination: TerminationDto,
}

impl From<&BundleAdjustmentReport> for BundleAdjustmentReportDto {
    fn from(r: &BundleAdjustmentReport) -> Self {
        Self {
            iterations: r.iterations,
            initial_cost: r.initial_cost,
            final_cost: r.final_cost,
            termination: r.termination.into(),
        }
    }
}

/// A refined point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AdjustedPointDto {
    /// The request's track id, when it had one.
    pub id: Option<String>,
    /// World coordinates in the adjusted frame; null where the method gave no starting
    /// point (the track was left out of the adjustment).
    pub position: Option<[f64; 3]>,
    /// The refined point has depth `<= 0` in a camera that observes it.
    pub behind_camera: bool,
    /// First-order 3x3 marginal covariance of `position` (world units squared, row-major)
    /// in the adjustment's gauge, for the pixel noise `covariance_pixel_sigma_px`. Present
    /// only with `options.bundle_adjustment.covariance: true`; null for a track left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[[f64; 3]; 3]>, nullable)]
    pub covariance: Option<Option<[[f64; 3]; 3]>>,
}

/// The cameras and one method's points after bundle adjustment started from them, with
/// the evaluation against ground truth before and after.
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
    "points": [{"id": "t0", "position": [0.02, -0.04, 2.1], "behind_camera": false}],
    "bundle_adjustment": {"iterations": 4, "initial_cost": 0.18, "final_cost": 0.17,
                          "termination": "converged_cost"},
    "points_behind_camera": [],
    "evaluation_before": null,
    "evaluation_after": null,
    "evaluation_error": null,
    "camera_errors": null
}))]
pub struct AdjustmentDto {
    /// The refined cameras, in request order (the intrinsics refined only with
    /// `refine_intrinsics`). Gauge: camera 0's pose and the distance between the centres of
    /// cameras 0 and 1 are the estimate's.
    pub cameras: Vec<EstimatedCameraDto>,
    /// One per track, in request order.
    pub points: Vec<AdjustedPointDto>,
    pub bundle_adjustment: BundleAdjustmentReportDto,
    /// Indices of the tracks whose refined point is behind a camera observing it.
    pub points_behind_camera: Vec<usize>,
    /// With ground-truth points: the method's points before the adjustment (the method's
    /// `evaluation`), over the same tracks as `evaluation_after`.
    pub evaluation_before: Option<PointEvaluationDto>,
    /// With ground-truth points: the refined points after similarity alignment.
    pub evaluation_after: Option<PointEvaluationDto>,
    /// Why `evaluation_after` is null although ground-truth points were given.
    pub evaluation_error: Option<String>,
    /// With ground-truth cameras: the refined cameras' errors relative to camera 0.
    pub camera_errors: Option<Vec<CameraErrorDto>>,
    /// With `covariance: true`: the pixel noise (standard deviation per coordinate) the
    /// points' covariances assume, given or estimated from the final cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance_pixel_sigma_px: Option<f64>,
    /// With `covariance: true`: why the points have no covariance (the information is
    /// singular: a point or a camera the observations do not determine).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance_error: Option<String>,
}

impl AdjustmentDto {
    /// The document of `adjusted`, with the ids of `request`'s cameras and tracks.
    pub fn new(
        adjusted: &AdjustedMethod,
        evaluation_before: Option<PointEvaluationDto>,
        request: &ReconstructionRequest,
    ) -> Self {
        let covariances = adjusted.covariances.as_ref().and_then(|c| c.as_ref().ok());
        let cameras = adjusted
            .cameras
            .iter()
            .zip(&request.cameras)
            .map(|(camera, dto)| EstimatedCameraDto::new(camera, dto.id.clone()))
            .collect();
        let points = adjusted
            .points
            .iter()
            .zip(&request.tracks)
            .enumerate()
            .map(|(index, (point, track))| AdjustedPointDto {
                id: track.id.clone(),
                position: point.as_ref().map(array),
                behind_camera: adjusted.points_behind_camera.binary_search(&index).is_ok(),
                covariance: covariances.map(|c| c.per_track[index].as_ref().map(rows)),
            })
            .collect();
        Self {
            cameras,
            points,
            bundle_adjustment: (&adjusted.report).into(),
            points_behind_camera: adjusted.points_behind_camera.clone(),
            evaluation_before,
            evaluation_after: adjusted.evaluation.as_ref().map(PointEvaluationDto::from),
            evaluation_error: adjusted.evaluation_error.clone(),
            camera_errors: adjusted
                .camera_errors
                .as_ref()
                .map(|errors| errors.iter().map(CameraErrorDto::from).collect()),
            covariance_pixel_sigma_px: covariances.map(|c| c.pixel_sigma_px),
            covariance_error: adjusted
                .covariances
                .as_ref()
                .and_then(|c| c.as_ref().err().cloned()),
        }
    }
}
