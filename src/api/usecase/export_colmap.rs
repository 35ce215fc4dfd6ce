//! A triangulation as a COLMAP sparse model: one camera and one image per request camera,
//! the points with status ok as `points3D` with their tracks (docs/api.md, Output formats).

use std::collections::HashSet;

use crate::api::config::Limits;
use crate::api::dto::camera::{CameraDto, convert_cameras};
use crate::api::dto::point::CameraRef;
use crate::api::dto::triangulate::{PointResultDto, TriangulateRequest};
use crate::api::error::{ApiError, InvalidKind, internal};
use crate::api::usecase::exported::{mean_error, written};
use crate::geometry::{CameraModel, CameraModelId, Intrinsics, LensCamera, rotation};
use crate::io::colmap::{
    ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, Point2D, TrackElement, write_zip,
};

/// Grey: triangulation knows no colours.
const GREY: [u8; 3] = [128, 128, 128];

/// COLMAP's error of a point whose error is not known.
const UNKNOWN_ERROR: f64 = -1.0;

/// Relative skew below which a decomposed projection counts as skew-free.
const SKEW_TOLERANCE: f64 = 1e-9;

/// The zip of the COLMAP text model of `request` with `points` (one method's, in point
/// order).
///
/// # Errors
/// 422 naming a camera COLMAP's files cannot hold (skew, 12 distortion coefficients).
pub fn colmap_zip(
    request: &TriangulateRequest,
    points: &[PointResultDto],
    limits: &Limits,
) -> Result<Vec<u8>, ApiError> {
    let model = colmap_model(request, points, limits)?;
    write_zip(&model).map_err(|e| internal("writing a colmap zip", e))
}

/// The COLMAP model of `request` with `points`.
///
/// # Errors
/// As [`colmap_zip`].
pub fn colmap_model(
    request: &TriangulateRequest,
    points: &[PointResultDto],
    limits: &Limits,
) -> Result<ColmapModel, ApiError> {
    let (lenses, ids) = convert_cameras(&request.cameras, limits)?;
    let mut cameras = Vec::with_capacity(lenses.len());
    let mut images = Vec::with_capacity(lenses.len());
    for (i, (dto, lens)) in request.cameras.iter().zip(&lenses).enumerate() {
        let id = u32::try_from(i + 1).map_err(|e| internal("numbering cameras", e))?;
        let model = colmap_lens(dto, lens, &format!("/cameras/{i}"))?;
        cameras.push(ColmapCamera::new(id, model).map_err(|e| internal("colmap camera", e))?);
        let pose = lens.pinhole().cam_from_world();
        let t = pose.translation;
        images.push(ColmapImage {
            image_id: id,
            camera_id: id,
            name: dto.id.clone().unwrap_or_else(|| format!("camera_{i}")),
            quaternion_wxyz: dto
                .quaternion
                .unwrap_or_else(|| rotation::to_quaternion(&pose.rotation)),
            translation: [t.x, t.y, t.z],
            points2d: Vec::new(),
        });
    }
    let point_ids = point_ids(points);
    let mut points3d = Vec::new();
    for (k, (result, point_id)) in points.iter().zip(point_ids).enumerate() {
        let Some(xyz) = written(result) else {
            continue;
        };
        let observations = request.points.get(k).map_or(&[][..], |p| &p.observations);
        let mut track = Vec::with_capacity(observations.len());
        for observation in observations {
            let camera = match &observation.camera {
                CameraRef::Index(c) => Some(*c),
                CameraRef::Id(name) => ids.get(name).copied(),
            };
            let Some(image) = camera.and_then(|c| images.get_mut(c)) else {
                return Err(internal("exporting", format!("point {k}: unknown camera")));
            };
            let point2d_idx = u32::try_from(image.points2d.len())
                .map_err(|e| internal("numbering keypoints", e))?;
            image.points2d.push(Point2D {
                xy: observation.pixel,
                point3d_id: Some(point_id),
            });
            track.push(TrackElement {
                image_id: image.image_id,
                point2d_idx,
            });
        }
        points3d.push(ColmapPoint {
            point3d_id: point_id,
            xyz,
            rgb: GREY,
            error: mean_error(result).unwrap_or(UNKNOWN_ERROR),
            track,
        });
    }
    ColmapModel::from_parts(cameras, images, points3d).map_err(|e| internal("colmap model", e))
}

/// POINT3D_IDs: every point's id when all are distinct decimal `u64`s, else `1..=n`.
fn point_ids(points: &[PointResultDto]) -> Vec<u64> {
    let mut seen = HashSet::with_capacity(points.len());
    let numeric: Option<Vec<u64>> = points
        .iter()
        .map(|p| {
            let id = p.id.as_deref()?;
            if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            let id: u64 = id.parse().ok()?;
            seen.insert(id).then_some(id)
        })
        .collect();
    numeric.unwrap_or_else(|| (1..=points.len() as u64).collect())
}

/// The COLMAP lens of a camera; errors point under `base`.
fn colmap_lens(dto: &CameraDto, lens: &LensCamera, base: &str) -> Result<CameraModel, ApiError> {
    if dto.model.is_some() {
        return Ok(*lens.model());
    }
    let k = *lens.pinhole().intrinsics();
    if dto.projection.is_some() {
        if k.skew.abs() > SKEW_TOLERANCE * k.fx.abs().max(k.fy.abs()) {
            return Err(unwritable(
                format!("{base}/projection"),
                format!(
                    "a COLMAP camera has no skew, the projection's is {}",
                    k.skew
                ),
            ));
        }
        return lens_model(CameraModelId::Pinhole, &k, &[], base);
    }
    if k.skew != 0.0 {
        return Err(unwritable(
            format!("{base}/intrinsics/skew"),
            format!("a COLMAP camera has no skew, got {}", k.skew),
        ));
    }
    match dto.distortion.as_deref() {
        None => lens_model(CameraModelId::Pinhole, &k, &[], base),
        Some(d) if d.len() == 4 => lens_model(CameraModelId::OpenCv, &k, d, base),
        Some(d) if d.len() == 5 || d.len() == 8 => {
            let mut full = [0.0; 8];
            full[..d.len()].copy_from_slice(d);
            lens_model(CameraModelId::FullOpenCv, &k, &full, base)
        }
        Some(d) => Err(unwritable(
            format!("{base}/distortion"),
            format!(
                "{} distortion coefficients have no COLMAP model (4 give OPENCV, 5 or 8 FULL_OPENCV)",
                d.len()
            ),
        )),
    }
}

/// A COLMAP model of `K` and `coefficients`, sized `ceil(2 cx) x ceil(2 cy)`.
fn lens_model(
    id: CameraModelId,
    k: &Intrinsics,
    coefficients: &[f64],
    base: &str,
) -> Result<CameraModel, ApiError> {
    let mut params = vec![k.fx, k.fy, k.cx, k.cy];
    params.extend_from_slice(coefficients);
    let side = |c: f64| ((2.0 * c).ceil() as u64).max(1);
    CameraModel::new(id, &params, side(k.cx), side(k.cy))
        .map_err(|e| unwritable(base.to_owned(), e))
}

fn unwritable(pointer: String, reason: impl ToString) -> ApiError {
    ApiError::invalid(InvalidKind::Camera, pointer, reason)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::dto::method::StatusDto;

    fn point(id: Option<&str>) -> PointResultDto {
        PointResultDto {
            id: id.map(str::to_owned),
            position: Some([0.0; 3]),
            status: StatusDto::Ok,
            reprojection_errors_px: vec![Some(1.0), None, Some(2.0)],
            angular_errors_deg: vec![],
            depths: vec![],
            parallax_deg: None,
            covariance: None,
            optimality: None,
        }
    }

    #[test]
    fn numeric_distinct_ids_are_kept_and_any_other_numbers_them_all() {
        assert_eq!(point_ids(&[point(Some("7")), point(Some("3"))]), [7, 3]);
        assert_eq!(point_ids(&[point(Some("7")), point(Some("p"))]), [1, 2]);
        assert_eq!(point_ids(&[point(Some("7")), point(Some("7"))]), [1, 2]);
        assert_eq!(point_ids(&[point(Some("+7")), point(None)]), [1, 2]);
        assert_eq!(mean_error(&point(None)), Some(1.5));
    }
}
