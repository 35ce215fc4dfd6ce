//! Camera DTOs and their conversion into validated [`Camera`]s, with JSON pointers on errors.

use std::collections::HashMap;

use nalgebra::{Matrix3, Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::config::Limits;
use crate::api::error::{ApiError, InvalidKind};
use crate::geometry::{
    Camera, CameraModel, CameraModelError, GeometryError, Intrinsics, LensCamera, Pose, rotation,
};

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

/// A calibrated camera: its lens, its `cam_from_world` pose, optional pose uncertainty.
///
/// - Lens: exactly one of `intrinsics` (pinhole `K`, optionally with OpenCV's
///   `distortion`) or a COLMAP `model` with its `params`, `width` and `height`.
/// - Rotation (`cam_from_world`): exactly one of `rotation` (3x3, rows), `quaternion`
///   (`[w, x, y, z]`, Hamilton, COLMAP's `QW QX QY QZ`) or `rotation_vector` (radians,
///   OpenCV's `rvec`).
/// - Position: exactly one of `translation` (`x_cam = R X + t`; COLMAP's `T`, OpenCV's
///   `tvec`) or `center` (`c = -R^T t`).
/// - Or a 3x4 `projection` matrix `P = K [R | t]` (any scale) instead of all of those.
///
/// With lens distortion every method triangulates the undistorted rays and reprojection
/// errors are those of the original, distorted image (docs/triangulation.md).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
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
    /// OpenCV's distortion coefficients with `intrinsics`, in OpenCV's order and model:
    /// `[k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4]]]]` (4, 5, 8 or 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = json!([-0.28, 0.09, 0.0012, -0.0007]))]
    pub distortion: Option<Vec<f64>>,
    /// A COLMAP camera model by name, instead of `intrinsics`: SIMPLE_PINHOLE, PINHOLE,
    /// SIMPLE_RADIAL, RADIAL, OPENCV, OPENCV_FISHEYE, FULL_OPENCV, SIMPLE_RADIAL_FISHEYE,
    /// RADIAL_FISHEYE or THIN_PRISM_FISHEYE.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "OPENCV")]
    pub model: Option<String>,
    /// The model's parameters in COLMAP's order (`src/colmap/sensor/models.h`), e.g.
    /// OPENCV: `[fx, fy, cx, cy, k1, k2, p1, p2]`; pixel coordinates as in the
    /// observations (COLMAP's own files put the centre of the top-left pixel at (0.5, 0.5)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = json!([800.0, 790.0, 320.0, 240.0, -0.28, 0.09, 0.0012, -0.0007]))]
    pub params: Option<Vec<f64>>,
    /// Image width in pixels, with `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub width: Option<u64>,
    /// Image height in pixels, with `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub height: Option<u64>,
    /// `cam_from_world` rotation, row-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[[f64; 3]; 3]>,
    /// `cam_from_world` rotation as a unit quaternion `[w, x, y, z]` (Hamilton; COLMAP's
    /// `QW QX QY QZ`); a norm off 1 by more than 1e-6 is rejected, not normalised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
    /// `cam_from_world` rotation as a rotation vector, axis times angle in radians
    /// (OpenCV's `rvec`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_vector: Option<[f64; 3]>,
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
    /// The validated camera with its lens; errors point at `{base}/<field>`.
    pub fn to_camera(&self, base: &str) -> Result<LensCamera, ApiError> {
        if let Some(projection) = &self.projection {
            if let Some(field) = self.pose_and_lens_fields().first() {
                return Err(camera_error(
                    format!("{base}/{field}"),
                    "give either a projection or a lens with a pose, not both",
                ));
            }
            let p = Matrix3x4::from_fn(|r, c| projection[r][c]);
            return Camera::from_projection_matrix(&p)
                .map(LensCamera::from_pinhole)
                .map_err(|e| camera_error(format!("{base}/projection"), e));
        }
        let model = self.lens(base)?;
        let rotation = self.rotation(base)?;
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
            .map_err(|e| geometry_error(e, base, self.rotation_field()))?;
        LensCamera::new(model, pose).map_err(|e| camera_error(base.to_owned(), e))
    }

    /// The fields a projection replaces, in declaration order, that are present.
    fn pose_and_lens_fields(&self) -> Vec<&'static str> {
        [
            ("intrinsics", self.intrinsics.is_some()),
            ("distortion", self.distortion.is_some()),
            ("model", self.model.is_some()),
            ("params", self.params.is_some()),
            ("width", self.width.is_some()),
            ("height", self.height.is_some()),
            ("rotation", self.rotation.is_some()),
            ("quaternion", self.quaternion.is_some()),
            ("rotation_vector", self.rotation_vector.is_some()),
            ("translation", self.translation.is_some()),
            ("center", self.center.is_some()),
        ]
        .into_iter()
        .filter_map(|(field, present)| present.then_some(field))
        .collect()
    }

    /// The lens: `intrinsics` (with `distortion`) or a COLMAP `model`.
    fn lens(&self, base: &str) -> Result<CameraModel, ApiError> {
        if self.intrinsics.is_none() && self.model.is_none() {
            return Err(camera_error(
                format!("{base}/intrinsics"),
                "missing: give intrinsics, a model with params, or a projection",
            ));
        }
        lens(
            self.intrinsics,
            self.distortion.as_deref(),
            self.model.as_deref(),
            self.params.as_deref(),
            self.width,
            self.height,
            base,
        )
    }

    /// The `cam_from_world` rotation from whichever one of its three forms is given.
    fn rotation(&self, base: &str) -> Result<Matrix3<f64>, ApiError> {
        let given: Vec<&str> = [
            ("rotation", self.rotation.is_some()),
            ("quaternion", self.quaternion.is_some()),
            ("rotation_vector", self.rotation_vector.is_some()),
        ]
        .into_iter()
        .filter_map(|(field, present)| present.then_some(field))
        .collect();
        if given.len() > 1 {
            return Err(camera_error(
                format!("{base}/{}", given[1]),
                format!(
                    "give exactly one of rotation, quaternion or rotation_vector, got {}",
                    given.join(" and ")
                ),
            ));
        }
        let rotation = if let Some(q) = self.quaternion {
            rotation::from_unit_quaternion(q)
        } else if let Some(v) = self.rotation_vector {
            rotation::from_rotation_vector(v)
        } else if let Some(r) = self.rotation {
            Ok(Matrix3::from_fn(|i, j| r[i][j]))
        } else {
            return Err(camera_error(
                format!("{base}/rotation"),
                "missing: give one of rotation, quaternion or rotation_vector (or a projection)",
            ));
        };
        let at = format!("{base}/{}", self.rotation_field());
        rotation.map_err(|e| match e {
            GeometryError::NonFinite { .. } => camera_error(at, "not a finite number"),
            other => camera_error(at, other),
        })
    }

    /// The name of the rotation field given (`rotation` when none is).
    fn rotation_field(&self) -> &'static str {
        if self.quaternion.is_some() {
            "quaternion"
        } else if self.rotation_vector.is_some() {
            "rotation_vector"
        } else {
            "rotation"
        }
    }
}

/// A validated lens from a camera's lens fields: exactly one of `intrinsics` (pinhole `K`,
/// with OpenCV's `distortion` optionally) or a COLMAP `model` with its `params`, `width` and
/// `height`. Errors point at `{base}/<field>` (or an entry of `params` / `distortion`).
/// Shared by the cameras of triangulation and of reconstruction requests.
pub fn lens(
    intrinsics: Option<IntrinsicsDto>,
    distortion: Option<&[f64]>,
    model: Option<&str>,
    params: Option<&[f64]>,
    width: Option<u64>,
    height: Option<u64>,
    base: &str,
) -> Result<CameraModel, ApiError> {
    let Some(name) = model else {
        let Some(intrinsics) = intrinsics else {
            return Err(camera_error(
                format!("{base}/intrinsics"),
                "missing: give intrinsics or a model with params",
            ));
        };
        for (field, present) in [
            ("params", params.is_some()),
            ("width", width.is_some()),
            ("height", height.is_some()),
        ] {
            if present {
                return Err(camera_error(
                    format!("{base}/{field}"),
                    "goes with a COLMAP model, not with intrinsics",
                ));
            }
        }
        let intrinsics = intrinsics.to_intrinsics(&format!("{base}/intrinsics"))?;
        let model = match distortion {
            None => CameraModel::from_intrinsics(intrinsics),
            Some(distortion) => CameraModel::from_opencv(intrinsics, distortion),
        };
        return model.map_err(|e| lens_error(e, &format!("{base}/distortion")));
    };
    if intrinsics.is_some() {
        return Err(camera_error(
            format!("{base}/model"),
            "give either intrinsics or a model, not both",
        ));
    }
    if distortion.is_some() {
        return Err(camera_error(
            format!("{base}/distortion"),
            "goes with intrinsics: a COLMAP model takes its coefficients in params",
        ));
    }
    let params = params.ok_or_else(|| {
        camera_error(
            format!("{base}/params"),
            "missing: a model needs its params",
        )
    })?;
    let (Some(width), Some(height)) = (width, height) else {
        let field = if width.is_none() { "width" } else { "height" };
        return Err(camera_error(
            format!("{base}/{field}"),
            "missing: a COLMAP model needs the image width and height",
        ));
    };
    CameraModel::from_colmap(name, params, width, height).map_err(|e| match e {
        CameraModelError::UnknownModel { .. } | CameraModelError::UnsupportedModel { .. } => {
            camera_error(format!("{base}/model"), e)
        }
        CameraModelError::EmptyImage { width: 0, .. } => camera_error(format!("{base}/width"), e),
        CameraModelError::EmptyImage { .. } => camera_error(format!("{base}/height"), e),
        other => lens_error(other, &format!("{base}/params")),
    })
}

/// A lens model error pointed at `field` (`/params` or `/distortion`), or at the entry it
/// names.
fn lens_error(error: CameraModelError, field: &str) -> ApiError {
    match &error {
        CameraModelError::NonFiniteParam { index, .. }
        | CameraModelError::NonPositiveFocal { index, .. } => {
            camera_error(format!("{field}/{index}"), error)
        }
        _ => camera_error(field.to_owned(), error),
    }
}

impl From<&Camera> for CameraDto {
    fn from(camera: &Camera) -> Self {
        let r = camera.cam_from_world().rotation;
        let t = camera.cam_from_world().translation;
        Self {
            intrinsics: Some((*camera.intrinsics()).into()),
            rotation: Some(std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))),
            translation: Some([t.x, t.y, t.z]),
            ..Self::default()
        }
    }
}

/// Validated cameras with their lenses (in request order) and their ids.
pub fn convert_cameras(
    cameras: &[CameraDto],
    limits: &Limits,
) -> Result<(Vec<LensCamera>, HashMap<String, usize>), ApiError> {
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
            intrinsics: Some(IntrinsicsDto {
                fx: 300.0,
                fy: 300.0,
                cx: 320.0,
                cy: 240.0,
                skew: 0.0,
            }),
            rotation: Some(rotation),
            center: Some([0.0, 0.0, -5.0]),
            ..CameraDto::default()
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
        let from_pose = *camera(IDENTITY).to_camera("/cameras/0").unwrap().pinhole();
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
        let back = *projection_only.to_camera("/cameras/0").unwrap().pinhole();
        assert!((back.center() - from_pose.center()).norm() < 1e-9);
        let both = dto.to_camera("/cameras/0").unwrap_err();
        assert!(
            both.to_string()
                .starts_with("/cameras/0/intrinsics: give either a projection")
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

    fn message(dto: &CameraDto) -> String {
        dto.to_camera("/cameras/3").unwrap_err().to_string()
    }

    #[test]
    fn quaternion_and_rotation_vector_give_the_rotation_they_name() {
        let angle: f64 = 0.3;
        let about_z = [
            [angle.cos(), -angle.sin(), 0.0],
            [angle.sin(), angle.cos(), 0.0],
            [0.0, 0.0, 1.0],
        ];
        let reference = *camera(about_z).to_camera("/c").unwrap().pinhole();
        let half = angle / 2.0;
        let forms = [
            CameraDto {
                rotation: None,
                quaternion: Some([half.cos(), 0.0, 0.0, half.sin()]),
                ..camera(IDENTITY)
            },
            CameraDto {
                rotation: None,
                rotation_vector: Some([0.0, 0.0, angle]),
                ..camera(IDENTITY)
            },
        ];
        for dto in forms {
            let back = *dto.to_camera("/c").unwrap().pinhole();
            let error =
                (back.cam_from_world().rotation - reference.cam_from_world().rotation).norm();
            assert!(error < 1e-15, "{dto:?}: {error}");
        }
    }

    #[test]
    fn two_rotation_forms_and_a_non_unit_quaternion_are_rejected_at_their_field() {
        let both = CameraDto {
            quaternion: Some([1.0, 0.0, 0.0, 0.0]),
            ..camera(IDENTITY)
        };
        assert_eq!(
            message(&both),
            "/cameras/3/quaternion: give exactly one of rotation, quaternion or rotation_vector, got rotation and quaternion"
        );
        let long = CameraDto {
            rotation: None,
            quaternion: Some([1.0 + 2e-6, 0.0, 0.0, 0.0]),
            ..camera(IDENTITY)
        };
        assert!(
            message(&long)
                .starts_with("/cameras/3/quaternion: quaternion [w, x, y, z] has norm 1.000002"),
            "{}",
            message(&long)
        );
    }

    fn opencv(params: Vec<f64>) -> CameraDto {
        CameraDto {
            intrinsics: None,
            model: Some("OPENCV".into()),
            params: Some(params),
            width: Some(640),
            height: Some(480),
            ..camera(IDENTITY)
        }
    }

    #[test]
    fn a_colmap_model_and_the_opencv_form_give_the_same_lens() {
        let coefficients = [-0.28, 0.09, 0.0012, -0.0007];
        let mut params = vec![300.0, 300.0, 320.0, 240.0];
        params.extend(coefficients);
        let colmap = opencv(params).to_camera("/c").unwrap();
        let distortion = CameraDto {
            distortion: Some(coefficients.to_vec()),
            ..camera(IDENTITY)
        }
        .to_camera("/c")
        .unwrap();
        assert!(!colmap.is_pinhole() && !distortion.is_pinhole());
        let point = nalgebra::Vector3::new(0.9, -0.6, 0.5);
        let (a, b) = (
            colmap.project(&point).unwrap(),
            distortion.project(&point).unwrap(),
        );
        assert!((a - b).norm() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn lens_errors_name_the_field_and_the_reason() {
        assert_eq!(
            message(&opencv(vec![300.0, 300.0, 320.0, 240.0, 0.1])),
            "/cameras/3/params: OPENCV takes 8 params (fx, fy, cx, cy, k1, k2, p1, p2), got 5"
        );
        let unknown = CameraDto {
            model: Some("KANNALA".into()),
            ..opencv(vec![0.0; 8])
        };
        assert!(
            message(&unknown).starts_with(
                "/cameras/3/model: unknown camera model KANNALA (supported: SIMPLE_PINHOLE, "
            ),
            "{}",
            message(&unknown)
        );
        let mut nan = vec![300.0, 300.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0];
        nan[5] = f64::NAN;
        assert!(message(&opencv(nan)).starts_with("/cameras/3/params/5: "));
        let both = CameraDto {
            intrinsics: camera(IDENTITY).intrinsics,
            ..opencv(vec![300.0, 300.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0])
        };
        assert_eq!(
            message(&both),
            "/cameras/3/model: give either intrinsics or a model, not both"
        );
        let neither = CameraDto {
            intrinsics: None,
            ..camera(IDENTITY)
        };
        assert!(message(&neither).starts_with("/cameras/3/intrinsics: missing"));
        let no_size = CameraDto {
            height: None,
            ..opencv(vec![300.0, 300.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0])
        };
        assert!(message(&no_size).starts_with("/cameras/3/height: missing"));
        let short = CameraDto {
            distortion: Some(vec![0.1, 0.2, 0.3]),
            ..camera(IDENTITY)
        };
        assert!(
            message(&short).starts_with("/cameras/3/distortion: distortion takes 4, 5, 8 or 12"),
            "{}",
            message(&short)
        );
    }
}
