//! Bundle adjustment inside the reconstruction pipeline: the estimated cameras and one
//! triangulation method's points refined together, and evaluated against the truth.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::bundle_adjustment::{
    BundleAdjustmentOptions, BundleAdjustmentProblem, BundleAdjustmentReport, IntrinsicsRefinement,
    Loss, Observation, RefinedIntrinsics, adjust, point_covariances,
};
use super::evaluation::{
    CameraError, EstimatedCamera, PointEvaluation, camera_errors, evaluate_positions,
};
use crate::geometry::{Camera, Pose};
use crate::triangulation::{PointResult, Track};

/// The settings of a reconstruction's bundle adjustment; the other options of
/// [`BundleAdjustmentOptions`] keep their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdjustmentSettings {
    /// Default `squared` (plain least squares).
    pub loss: Loss,
    /// The robust loss's scale, pixels. Default 1.
    pub loss_scale_px: f64,
    /// Refine every camera's focal length(s) and principal point, each camera its own.
    /// Default false.
    pub refine_intrinsics: bool,
    /// Default 100.
    pub max_iterations: usize,
    /// Also each refined point's first-order 3x3 covariance ([`point_covariances`]).
    /// Default false (and then left out of the serialised settings).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub covariance: bool,
    /// The pixel noise (standard deviation per coordinate) the covariances assume; `None`
    /// estimates it from the final cost. Default `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pixel_sigma_px: Option<f64>,
}

impl Default for AdjustmentSettings {
    fn default() -> Self {
        let defaults = BundleAdjustmentOptions::default();
        Self {
            loss: defaults.loss,
            loss_scale_px: defaults.loss_scale_px,
            refine_intrinsics: false,
            max_iterations: defaults.max_iterations,
            covariance: false,
            pixel_sigma_px: None,
        }
    }
}

impl AdjustmentSettings {
    /// The options of [`adjust`] these settings stand for.
    pub fn options(&self) -> BundleAdjustmentOptions {
        BundleAdjustmentOptions {
            loss: self.loss,
            loss_scale_px: self.loss_scale_px,
            refine_intrinsics: if self.refine_intrinsics {
                IntrinsicsRefinement::All(RefinedIntrinsics::ALL)
            } else {
                IntrinsicsRefinement::Fixed
            },
            max_iterations: self.max_iterations,
            ..BundleAdjustmentOptions::default()
        }
    }
}

/// One method's points and the estimated cameras after bundle adjustment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdjustedMethod {
    /// The refined cameras, in input order (the intrinsics refined with
    /// `refine_intrinsics`). Gauge: camera 0's pose and the distance between the centres of
    /// cameras 0 and 1 are those of the estimate the adjustment started from.
    pub cameras: Vec<EstimatedCamera>,
    /// Per track, the refined point; `None` where the method gave no starting point (such
    /// tracks are left out of the adjustment).
    pub points: Vec<Option<Vector3<f64>>>,
    pub report: BundleAdjustmentReport,
    /// Tracks whose refined point has depth `<= 0` in a camera that observes it, ascending.
    pub points_behind_camera: Vec<usize>,
    /// With ground-truth points: the refined points' errors after similarity alignment
    /// (over the same tracks as the method's own evaluation).
    pub evaluation: Option<PointEvaluation>,
    /// Why `evaluation` is missing although ground-truth points were given.
    pub evaluation_error: Option<String>,
    /// With ground-truth cameras: the refined cameras' errors relative to camera 0.
    pub camera_errors: Option<Vec<CameraError>>,
    /// With [`AdjustmentSettings::covariance`]: the refined points' covariances, or why
    /// there are none.
    pub covariances: Option<Result<AdjustedCovariances, String>>,
}

/// The first-order covariances of a reconstruction's refined points, in the adjustment's
/// gauge (see [`point_covariances`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdjustedCovariances {
    /// Per track, its point's 3x3 covariance (world units squared); `None` for a track
    /// left out of the adjustment.
    pub per_track: Vec<Option<Matrix3<f64>>>,
    /// The pixel noise they assume: the given one or the one estimated from the residuals.
    pub pixel_sigma_px: f64,
}

/// Adjusts `cameras` and one method's `points` (one per track of `tracks`, pixels in the
/// cameras' pinhole images) to minimise the reprojection cost of `settings`, and evaluates
/// the result against the truth when given.
///
/// # Method
/// Every track with a starting position becomes a point of a [`BundleAdjustmentProblem`]
/// of distortion-free cameras; [`adjust`] refines every pose but camera 0's (and the
/// intrinsics on request) and every point; the refined points are aligned onto
/// `truth_points` by a least-squares similarity and their errors measured, as the
/// pipeline's own evaluation does.
///
/// # Errors
/// Why the adjustment could not run or gave no valid camera (the message names it), e.g. a
/// camera that observes no positioned point.
pub fn adjust_reconstruction(
    cameras: &[EstimatedCamera],
    tracks: &[Track],
    points: &[PointResult],
    settings: &AdjustmentSettings,
    truth_points: Option<&[Vector3<f64>]>,
    truth_cameras: Option<&[Pose]>,
) -> Result<AdjustedMethod, String> {
    let pinholes: Vec<Camera> = cameras
        .iter()
        .map(EstimatedCamera::camera)
        .collect::<Result<_, _>>()
        .map_err(|e| format!("an estimated camera is not valid: {e}"))?;
    let mut positions = Vec::new();
    let mut track_of_point = Vec::new();
    let mut observations = Vec::new();
    for (track, (t, p)) in tracks.iter().zip(points).enumerate() {
        let Some(position) = p.position else { continue };
        let point = positions.len();
        positions.push(position);
        track_of_point.push(track);
        for o in &t.observations {
            observations.push(Observation::new(o.camera, point, o.pixel));
        }
    }
    let problem = BundleAdjustmentProblem::from_pinhole(&pinholes, positions, observations);
    let options = settings.options();
    let adjustment = adjust(&problem, &options).map_err(|e| e.to_string())?;
    let covariances = settings.covariance.then(|| {
        point_covariances(&problem, &adjustment, &options, settings.pixel_sigma_px)
            .map(|found| {
                let mut per_track = vec![None; tracks.len()];
                for (point, &track) in track_of_point.iter().enumerate() {
                    per_track[track] = Some(found.covariances[point]);
                }
                AdjustedCovariances {
                    per_track,
                    pixel_sigma_px: found.pixel_sigma_px,
                }
            })
            .map_err(|e| e.to_string())
    });
    let refined: Vec<EstimatedCamera> = adjustment
        .cameras
        .iter()
        .map(|c| EstimatedCamera {
            intrinsics: *c.model().intrinsics(),
            cam_from_world: *c.pinhole().cam_from_world(),
        })
        .collect();
    let mut refined_points = vec![None; tracks.len()];
    for (point, &track) in track_of_point.iter().enumerate() {
        refined_points[track] = Some(adjustment.points_in_world[point]);
    }
    let (evaluation, evaluation_error) = match truth_points {
        None => (None, None),
        Some(truth) => match evaluate_positions(&refined_points, truth) {
            Ok(evaluation) => (Some(evaluation), None),
            Err(error) => (None, Some(error.to_string())),
        },
    };
    let poses: Vec<Pose> = refined.iter().map(|c| c.cam_from_world).collect();
    Ok(AdjustedMethod {
        camera_errors: truth_cameras.map(|truth| camera_errors(&poses, truth)),
        cameras: refined,
        points: refined_points,
        report: adjustment.report,
        points_behind_camera: adjustment
            .points_behind_camera
            .iter()
            .map(|&p| track_of_point[p])
            .collect(),
        evaluation,
        evaluation_error,
        covariances,
    })
}
