use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::GeometryError;

/// Largest `|R^T R - I|` (Frobenius) and `|det R - 1|` accepted for a rotation matrix.
///
/// 1e-6 accepts rotations written with 7 significant digits (the usual text formats) and
/// rejects anything that would bias a triangulation by more than ~1e-6 rad.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// A rigid transform `x_cam = R X + t` (`R` is `cam_from_world`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Pose {
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    pub fn identity() -> Self {
        Self::new(Matrix3::identity(), Vector3::zeros())
    }

    /// The pose with `cam_from_world` rotation `R` and centre `c`: `t = -R c`.
    pub fn from_center(rotation: Matrix3<f64>, center_in_world: Vector3<f64>) -> Self {
        Self::new(rotation, -rotation * center_in_world)
    }

    /// The validated `cam_from_world` pose of a 3x3 rotation and a translation.
    ///
    /// # Errors
    /// As [`Pose::validate`].
    pub fn from_rotation_matrix(
        cam_from_world_rotation: Matrix3<f64>,
        translation: Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        let pose = Self::new(cam_from_world_rotation, translation);
        pose.validate()?;
        Ok(pose)
    }

    /// The validated `cam_from_world` pose of a unit quaternion `[w, x, y, z]` (Hamilton,
    /// COLMAP's `QW QX QY QZ` of images.txt) and a translation (COLMAP's `TX TY TZ`).
    ///
    /// # Errors
    /// As [`rotation::from_unit_quaternion`](super::rotation::from_unit_quaternion) (a norm
    /// off by more than 1e-6 is an error) and [`Pose::validate`].
    pub fn from_quaternion(
        cam_from_world_wxyz: [f64; 4],
        translation: Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        Self::from_rotation_matrix(
            super::rotation::from_unit_quaternion(cam_from_world_wxyz)?,
            translation,
        )
    }

    /// The validated `cam_from_world` pose of a rotation vector `[rx, ry, rz]` (radians,
    /// OpenCV's `rvec`, by the exponential map) and a translation (OpenCV's `tvec`).
    ///
    /// # Errors
    /// Non-finite components, as [`Pose::validate`].
    pub fn from_rotation_vector(
        cam_from_world_rvec: [f64; 3],
        translation: Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        Self::from_rotation_matrix(
            super::rotation::from_rotation_vector(cam_from_world_rvec)?,
            translation,
        )
    }

    /// Camera centre in world coordinates, `c = -R^T t`.
    pub fn center(&self) -> Vector3<f64> {
        -(self.rotation.transpose() * self.translation)
    }

    /// `R X + t`.
    pub fn transform(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point + self.translation
    }

    /// The inverse transform (`world_from_cam` for a `cam_from_world` pose).
    pub fn inverse(&self) -> Self {
        let r_t = self.rotation.transpose();
        Self::new(r_t, -(r_t * self.translation))
    }

    /// `self * other`: first `other`, then `self` (`c_from_a = c_from_b * b_from_a`).
    pub fn compose(&self, other: &Pose) -> Self {
        Self::new(
            self.rotation * other.rotation,
            self.rotation * other.translation + self.translation,
        )
    }

    /// Checks finite entries and that `R` is a rotation within [`ROTATION_TOLERANCE`].
    pub fn validate(&self) -> Result<(), GeometryError> {
        if self.rotation.iter().any(|x| !x.is_finite()) {
            return Err(GeometryError::NonFinite { field: "rotation" });
        }
        if self.translation.iter().any(|x| !x.is_finite()) {
            return Err(GeometryError::NonFinite {
                field: "translation",
            });
        }
        validate_rotation(&self.rotation)
    }
}

/// Checks `R^T R = I` and `det R = +1` within [`ROTATION_TOLERANCE`].
pub(crate) fn validate_rotation(rotation: &Matrix3<f64>) -> Result<(), GeometryError> {
    let det = rotation.determinant();
    if det < 0.0 {
        return Err(GeometryError::NotRightHanded { det });
    }
    let deviation = (rotation.transpose() * rotation - Matrix3::identity()).norm();
    if deviation > ROTATION_TOLERANCE || (det - 1.0).abs() > ROTATION_TOLERANCE {
        return Err(GeometryError::NotOrthonormal {
            deviation: deviation.max((det - 1.0).abs()),
            tolerance: ROTATION_TOLERANCE,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    #[test]
    fn center_and_translation_agree() {
        let r = rotation::exp(&Vector3::new(0.2, -0.1, 0.4));
        let c = Vector3::new(1.0, 2.0, 3.0);
        let pose = Pose::from_center(r, c);
        assert!((pose.center() - c).norm() < 1e-14);
        assert!(pose.transform(&c).norm() < 1e-14);
    }

    #[test]
    fn compose_with_inverse_is_identity() {
        let pose = Pose::from_center(rotation::exp(&Vector3::new(1.0, 0.2, 0.1)), Vector3::x());
        let id = pose.compose(&pose.inverse());
        assert!((id.rotation - Matrix3::identity()).norm() < 1e-14);
        assert!(id.translation.norm() < 1e-14);
    }

    #[test]
    fn the_three_rotation_forms_build_the_same_pose() {
        let rvec = [0.3, -0.8, 1.1];
        let r = rotation::exp(&Vector3::from(rvec));
        let q = rotation::to_quaternion(&r);
        let t = Vector3::new(1.0, -2.0, 0.5);
        let from_matrix = Pose::from_rotation_matrix(r, t).unwrap();
        let from_q = Pose::from_quaternion(q, t).unwrap();
        let from_v = Pose::from_rotation_vector(rvec, t).unwrap();
        assert!((from_q.rotation - r).norm() < 1e-15);
        assert!((from_v.rotation - r).norm() < 1e-15);
        assert_eq!(from_matrix.translation, t);
        assert!(matches!(
            Pose::from_quaternion([1.0, 0.0, 0.0, 0.01], t),
            Err(GeometryError::NonUnitQuaternion { .. })
        ));
        assert!(matches!(
            Pose::from_rotation_matrix(Matrix3::identity() * 1.01, t),
            Err(GeometryError::NotOrthonormal { .. })
        ));
        assert_eq!(
            Pose::from_rotation_vector(rvec, Vector3::new(0.0, f64::NAN, 0.0)),
            Err(GeometryError::NonFinite {
                field: "translation"
            })
        );
    }

    #[test]
    fn rejects_reflections_and_non_orthonormal_matrices() {
        let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let err = Pose::new(reflection, Vector3::zeros())
            .validate()
            .unwrap_err();
        assert_eq!(err.to_string(), "not a rotation: det = -1.000");
        let scaled = Matrix3::identity() * 1.01;
        assert!(matches!(
            Pose::new(scaled, Vector3::zeros()).validate(),
            Err(GeometryError::NotOrthonormal { .. })
        ));
        let mut nan = Pose::identity();
        nan.translation.y = f64::INFINITY;
        assert_eq!(
            nan.validate(),
            Err(GeometryError::NonFinite {
                field: "translation"
            })
        );
    }
}
