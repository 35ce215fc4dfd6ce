//! Camera DTOs and their conversion into validated [`Camera`]s, with JSON pointers on errors.

use std::collections::HashMap;

use nalgebra::{Matrix3, Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::config::Limits;
use crate::api::error::{ApiError, InvalidKind};
use crate::geometry::{Camera, GeometryError, Intrinsics, Pose};

/// Pinhole intrinsics in pixels: `K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0, "skew": 0.0}))]
pub struct IntrinsicsDto {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Default 0.
    #[serde(default)]
    pub skew: f64,
}

impl IntrinsicsDto {
    /// Validated intrinsics; errors point into `{base}/...`.
    pub fn to_intrinsics(self, base: &str) -> Result<Intrinsics, ApiError> {
        let intrinsics = Intrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            skew: self.skew,
        };
        intrinsics.validate().map_err(|e| match e {
            GeometryError::NonFinite { field } => {
                camera_error(format!("{base}/{field}"), "not a finite number")
            }
            other => camera_error(base.to_owned(), other),
        })?;
        Ok(intrinsics)
    }
}

impl From<Intrinsics> for IntrinsicsDto {
    fn from(k: Intrinsics) -> Self {
        Self {
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            skew: k.skew,
        }
    }
}

/// A calibrated camera: `intrinsics`, the `cam_from_world` `rotation` (3x3, rows) and exactly
/// one of `translation` (`x_cam = R X + t`) or `center` (`c = -R^T t`); or a 3x4
/// `projection` matrix `P = K [R | t]` (any scale) instead of all of those.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "id": "left",
    "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0, "skew": 0.0},
    "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    "center": [0.0, 0.0, -5.0]
}))]
pub struct CameraDto {
    /// Optional name that observations may use instead of the camera's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intrinsics: Option<IntrinsicsDto>,
    /// `cam_from_world` rotation, row-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[[f64; 3]; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f64; 3]>,
    /// Camera centre in world coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// 3x4 projection matrix `K [R | t]`, row-major, any non-zero scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection: Option<[[f64; 4]; 3]>,
    /// Covariance (6x6, row-major, symmetric positive semi-definite) of the pose error
    /// `(w, n)`: `w` (entries 0-2) the rotation vector in radians, `n` (entries 3-5) the
    /// centre error in world units, defined by `R_given = R_true exp([w]x)` and
    /// `c_given = c_true + n` with `R` the `cam_from_world` rotation (so `w` is in world
    /// axes). Used by the `uncertainty` method and `options.covariance`. Give it or the
    /// sigmas, not both. Default: the pose is exact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_covariance: Option<[[f64; 6]; 6]>,
    /// Isotropic centre noise, world units, standard deviation per axis (`n ~ N(0, s^2 I3)`).
    /// Default 0 (when `rotation_sigma_deg` is given) or an exact pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_sigma: Option<f64>,
    /// Isotropic orientation noise, degrees, standard deviation per axis of the rotation
    /// vector `w` (`w ~ N(0, s^2 I3)`). Not the paper's rotation-noise angle: the paper draws
    /// a total angle `theta ~ N(0, s_r^2)` about a uniform random axis, whose per-axis
    /// sigma is `s_r / sqrt(3)`. Default 0 (when `position_sigma` is given) or exact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_sigma_deg: Option<f64>,
}

impl CameraDto {
    /// The validated camera; errors point at `{base}/<field>`.
    pub fn to_camera(&self, base: &str) -> Result<Camera, ApiError> {
        if let Some(projection) = &self.projection {
            if self.intrinsics.is_some()
                || self.rotation.is_some()
                || self.translation.is_some()
                || self.center.is_some()
            {
                return Err(camera_error(
                    format!("{base}/projection"),
                    "give either a projection or intrinsics with a pose, not both",
                ));
            }
            let p = Matrix3x4::from_fn(|r, c| projection[r][c]);
            return Camera::from_projection_matrix(&p)
                .map_err(|e| camera_error(format!("{base}/projection"), e));
        }
        let intrinsics = self
            .intrinsics
            .ok_or_else(|| {
                camera_error(
                    format!("{base}/intrinsics"),
                    "missing (or give a projection)",
                )
            })?
            .to_intrinsics(&format!("{base}/intrinsics"))?;
        let rotation = self.rotation.ok_or_else(|| {
            camera_error(format!("{base}/rotation"), "missing (or give a projection)")
        })?;
        let rotation = Matrix3::from_fn(|r, c| rotation[r][c]);
        let pose = match (self.translation, self.center) {
            (Some(t), None) => Pose::new(rotation, Vector3::from(t)),
            (None, Some(c)) => {
                if c.iter().any(|x| !x.is_finite()) {
                    return Err(camera_error(
                        format!("{base}/center"),
                        "not a finite number",
                    ));
                }
                Pose::from_center(rotation, Vector3::from(c))
            }
            (Some(_), Some(_)) => {
                return Err(camera_error(
                    format!("{base}/center"),
                    "give exactly one of translation or center, not both",
                ));
            }
            (None, None) => {
                return Err(camera_error(
                    format!("{base}/translation"),
                    "missing: give exactly one of translation or center",
                ));
            }
        };
        pose.validate()
            .map_err(|e| geometry_error(e, base, "rotation"))?;
        Camera::new(intrinsics, pose).map_err(|e| camera_error(base.to_owned(), e))
    }
}

impl From<&Camera> for CameraDto {
    fn from(camera: &Camera) -> Self {
        let r = camera.cam_from_world().rotation;
        let t = camera.cam_from_world().translation;
        Self {
            id: None,
            intrinsics: Some((*camera.intrinsics()).into()),
            rotation: Some(std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))),
            translation: Some([t.x, t.y, t.z]),
            center: None,
            projection: None,
            pose_covariance: None,
            position_sigma: None,
            rotation_sigma_deg: None,
        }
    }
}

/// Validated cameras (in request order) and their ids.
pub fn convert_cameras(
    cameras: &[CameraDto],
    limits: &Limits,
) -> Result<(Vec<Camera>, HashMap<String, usize>), ApiError> {
    if cameras.len() > limits.max_views_per_point {
        return Err(ApiError::invalid(
            InvalidKind::Limit,
            "/cameras",
            format!(
                "{} cameras exceed the limit of {}",
                cameras.len(),
                limits.max_views_per_point
            ),
        ));
    }
    let mut ids = HashMap::new();
    let mut out = Vec::with_capacity(cameras.len());
    for (i, dto) in cameras.iter().enumerate() {
        out.push(dto.to_camera(&format!("/cameras/{i}"))?);
        if let Some(id) = &dto.id
            && ids.insert(id.clone(), i).is_some()
        {
            return Err(ApiError::invalid(
                InvalidKind::Camera,
                format!("/cameras/{i}/id"),
                format!("duplicate camera id '{id}'"),
            ));
        }
    }
    Ok((out, ids))
}

fn camera_error(pointer: String, reason: impl ToString) -> ApiError {
    ApiError::invalid(InvalidKind::Camera, pointer, reason)
}

/// Points a geometry error at the field it names, under `base`.
fn geometry_error(error: GeometryError, base: &str, default_field: &str) -> ApiError {
    match &error {
        GeometryError::NonFinite { field } => {
            camera_error(format!("{base}/{field}"), "not a finite number")
        }
        GeometryError::NotRightHanded { .. } | GeometryError::NotOrthonormal { .. } => {
            camera_error(format!("{base}/rotation"), error)
        }
        _ => camera_error(format!("{base}/{default_field}"), error),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(rotation: [[f64; 3]; 3]) -> CameraDto {
        CameraDto {
            id: None,
            intrinsics: Some(IntrinsicsDto {
                fx: 300.0,
                fy: 300.0,
                cx: 320.0,
                cy: 240.0,
                skew: 0.0,
            }),
            rotation: Some(rotation),
            translation: None,
            center: Some([0.0, 0.0, -5.0]),
            projection: None,
            pose_covariance: None,
            position_sigma: None,
            rotation_sigma_deg: None,
        }
    }

    const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn a_reflection_is_rejected_at_the_rotation_pointer() {
        let reflection = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        let error = camera(reflection).to_camera("/cameras/1").unwrap_err();
        assert_eq!(
            error.to_string(),
            "/cameras/1/rotation: not a rotation: det = -1.000"
        );
    }

    #[test]
    fn projection_and_pose_forms_give_the_same_camera() {
        let from_pose = camera(IDENTITY).to_camera("/cameras/0").unwrap();
        let p = from_pose.projection_matrix();
        let dto = CameraDto {
            projection: Some(std::array::from_fn(|r| std::array::from_fn(|c| p[(r, c)]))),
            ..CameraDto::from(&from_pose)
        };
        let projection_only = CameraDto {
            intrinsics: None,
            rotation: None,
            translation: None,
            ..dto.clone()
        };
        let back = projection_only.to_camera("/cameras/0").unwrap();
        assert!((back.center() - from_pose.center()).norm() < 1e-9);
        let both = dto.to_camera("/cameras/0").unwrap_err();
        assert!(
            both.to_string()
                .starts_with("/cameras/0/projection: give either")
        );
    }

    #[test]
    fn exactly_one_of_translation_or_center_is_required() {
        let mut dto = camera(IDENTITY);
        dto.translation = Some([0.0; 3]);
        assert!(
            dto.to_camera("/c")
                .unwrap_err()
                .to_string()
                .starts_with("/c/center")
        );
        dto.translation = None;
        dto.center = None;
        assert!(
            dto.to_camera("/c")
                .unwrap_err()
                .to_string()
                .starts_with("/c/translation: missing")
        );
    }

    #[test]
    fn non_positive_focal_lengths_point_at_the_intrinsics() {
        let mut dto = camera(IDENTITY);
        dto.intrinsics.as_mut().unwrap().fx = -1.0;
        let error = dto.to_camera("/cameras/0").unwrap_err().to_string();
        assert!(
            error.starts_with("/cameras/0/intrinsics: focal lengths must be positive"),
            "{error}"
        );
    }
}
