//! The evaluation of a reconstruction against ground truth: the estimated cameras, the
//! points' errors after similarity alignment, the cameras' errors relative to camera 0.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::SfmError;
use crate::geometry::alignment::{ErrorStats, Similarity, point_errors_after_alignment};
use crate::geometry::rotation::{angle_between, angle_between_vectors};
use crate::geometry::{Camera, GeometryError, Intrinsics, Pose};
use crate::triangulation::PointResult;

/// An estimated camera: the given intrinsics and the estimated `cam_from_world` pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EstimatedCamera {
    pub intrinsics: Intrinsics,
    pub cam_from_world: Pose,
}

impl EstimatedCamera {
    pub fn camera(&self) -> Result<Camera, GeometryError> {
        Camera::new(self.intrinsics, self.cam_from_world)
    }
}

/// Point errors after aligning a method's points onto the true points (Umeyama).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointEvaluation {
    /// Maps the estimated points onto the truth: `truth ~ s R x + t`.
    pub alignment: Similarity,
    /// Per track: `|s R x + t - truth|`, `None` for tracks the method could not triangulate.
    pub errors: Vec<Option<f64>>,
    /// Over the triangulated tracks.
    pub stats: ErrorStats,
}

/// Camera errors relative to camera 0 (the gauge of the estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraError {
    pub camera: usize,
    /// Angle of `R_0i_est^T R_0i_true`, `R_0i = R_i R_0^T`, degrees.
    pub rotation_error_deg: f64,
    /// Angle between the relative translations `t_0i = t_i - R_0i t_0`, degrees.
    pub translation_direction_error_deg: f64,
}

/// Aligns the triangulated points onto the truth and measures each point's error.
pub fn evaluate_points(
    points: &[PointResult],
    truth: &[Vector3<f64>],
) -> Result<PointEvaluation, SfmError> {
    let positions: Vec<Option<Vector3<f64>>> = points.iter().map(|p| p.position).collect();
    evaluate_positions(&positions, truth)
}

/// [`evaluate_points`] of bare positions (`None`: no point for that track).
pub fn evaluate_positions(
    positions: &[Option<Vector3<f64>>],
    truth: &[Vector3<f64>],
) -> Result<PointEvaluation, SfmError> {
    let (mut estimated, mut matched) = (
        Vec::with_capacity(positions.len()),
        Vec::with_capacity(positions.len()),
    );
    for (p, t) in positions.iter().zip(truth) {
        if let Some(x) = p {
            estimated.push(*x);
            matched.push(*t);
        }
    }
    let (alignment, values) = point_errors_after_alignment(&estimated, &matched)?;
    let mut values_iter = values.iter();
    let errors = positions
        .iter()
        .map(|p| p.and_then(|_| values_iter.next().copied()))
        .collect();
    let stats = ErrorStats::from_values(&values).ok_or(SfmError::Alignment(
        crate::geometry::alignment::AlignmentError::TooFewPoints { got: 0 },
    ))?;
    Ok(PointEvaluation {
        alignment,
        errors,
        stats,
    })
}

/// Rotation and translation-direction errors of cameras 1.. relative to camera 0.
pub fn camera_errors(estimated: &[Pose], truth: &[Pose]) -> Vec<CameraError> {
    let relative = |poses: &[Pose], i: usize| {
        let r = poses[i].rotation * poses[0].rotation.transpose();
        (r, poses[i].translation - r * poses[0].translation)
    };
    (1..estimated.len().min(truth.len()))
        .map(|camera| {
            let (r_est, t_est) = relative(estimated, camera);
            let (r_true, t_true) = relative(truth, camera);
            CameraError {
                camera,
                rotation_error_deg: angle_between(&r_est, &r_true).to_degrees(),
                translation_direction_error_deg: angle_between_vectors(&t_est, &t_true)
                    .to_degrees(),
            }
        })
        .collect()
}
