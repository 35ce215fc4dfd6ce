//! Which points of a result a download holds, and the error it gives each.

use crate::api::dto::method::StatusDto;
use crate::api::dto::triangulate::PointResultDto;

/// Mean of a point's reprojection errors that exist.
pub fn mean_error(point: &PointResultDto) -> Option<f64> {
    let (sum, count) = point
        .reprojection_errors_px
        .iter()
        .flatten()
        .fold((0.0, 0usize), |(sum, count), e| (sum + e, count + 1));
    (count > 0).then(|| sum / count as f64)
}

/// Status `ok`.
pub(crate) fn is_ok(point: &PointResultDto) -> bool {
    point.status == StatusDto::Ok
}

/// Points written to PLY and COLMAP: status ok with a position.
pub(crate) fn written(point: &PointResultDto) -> Option<[f64; 3]> {
    if is_ok(point) { point.position } else { None }
}
