//! Rotation helpers: exponential and logarithm maps, quaternions, projection onto SO(3).

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

use super::GeometryError;

/// Largest `| |q| - 1 |` that [`from_unit_quaternion`] accepts.
///
/// 1e-6 accepts quaternions written with 7 significant digits and nothing that would move a
/// rotation by more than about 1e-6 rad once normalised.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// Skew-symmetric matrix `[v]x` with `[v]x w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation from a rotation vector (axis times angle in radians): `exp([w]x)` (Rodrigues).
pub fn exp(rotation_vector: &Vector3<f64>) -> Matrix3<f64> {
    Rotation3::new(*rotation_vector).into_inner()
}

/// Rotation vector of a rotation matrix: `log(R)`, angle in `[0, pi]`.
///
/// # Method
/// `v = vee(R - R^T) / 2 = sin(theta) a` and `theta = atan2(|v|, (tr R - 1) / 2)`;
/// `w = v theta / sin(theta)` (series near 0); near `pi` the axis is the largest column of
/// `((R + R^T) / 2 - cos I) / (1 - cos) = a a^T`, its sign taken from `v`. `R` is re-orthonormalised first.
pub fn log(rotation: &Matrix3<f64>) -> Vector3<f64> {
    let r = project_to_so3(rotation);
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) / 2.0;
    let sin = v.norm();
    let cos = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let theta = sin.atan2(cos);
    if theta < 1e-5 {
        v * (1.0 + theta * theta / 6.0)
    } else if theta < std::f64::consts::PI - 1e-3 {
        v * (theta / sin)
    } else {
        // (R + R^T) / 2 = cos I + (1 - cos) a a^T: the skew part, large near pi, drops out.
        let sym = ((r + r.transpose()) / 2.0 - Matrix3::identity() * cos) / (1.0 - cos);
        let column = (0..3)
            .map(|j| sym.column(j).into_owned())
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap_or_else(Vector3::x);
        let axis = column.normalize();
        let sign = if axis.dot(&v) < 0.0 { -1.0 } else { 1.0 };
        axis * (sign * theta)
    }
}

/// Rotation about a unit `axis` by `angle` radians.
pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(*axis), angle).into_inner()
}

/// Rotation of a quaternion `(w, x, y, z)`; the quaternion is normalised first.
pub fn from_quaternion(w: f64, x: f64, y: f64, z: f64) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
        .to_rotation_matrix()
        .into_inner()
}

/// The rotation of a unit quaternion `[w, x, y, z]`, Hamilton convention (COLMAP's
/// `QW QX QY QZ`, Eigen's `Quaternion(w, x, y, z)`): with `v = (x, y, z)`,
/// `R = I + 2 w [v]x + 2 [v]x^2`, so `q` and `-q` give the same rotation.
///
/// A norm within [`QUATERNION_NORM_TOLERANCE`] of 1 is divided out first (rounding in text
/// files); a larger deviation is an error, not normalised away.
///
/// # Errors
/// A non-finite component, or `| |q| - 1 | > QUATERNION_NORM_TOLERANCE`.
pub fn from_unit_quaternion(quaternion_wxyz: [f64; 4]) -> Result<Matrix3<f64>, GeometryError> {
    if quaternion_wxyz.iter().any(|c| !c.is_finite()) {
        return Err(GeometryError::NonFinite {
            field: "quaternion",
        });
    }
    let norm = quaternion_wxyz.iter().map(|c| c * c).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(GeometryError::NonUnitQuaternion {
            norm,
            tolerance: QUATERNION_NORM_TOLERANCE,
        });
    }
    let [w, x, y, z] = quaternion_wxyz.map(|c| c / norm);
    Ok(Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ))
}

/// The rotation of a rotation vector `[rx, ry, rz]` (axis times angle in radians, OpenCV's
/// `rvec`): the exponential map [`exp`], any angle (beyond `pi` it wraps around).
///
/// # Errors
/// A non-finite component.
pub fn from_rotation_vector(rotation_vector: [f64; 3]) -> Result<Matrix3<f64>, GeometryError> {
    if rotation_vector.iter().any(|c| !c.is_finite()) {
        return Err(GeometryError::NonFinite {
            field: "rotation_vector",
        });
    }
    Ok(exp(&Vector3::from(rotation_vector)))
}

/// Unit quaternion `(w, x, y, z)` with `w >= 0` of a rotation matrix.
pub fn to_quaternion(rotation: &Matrix3<f64>) -> [f64; 4] {
    let r = Rotation3::from_matrix_unchecked(project_to_so3(rotation));
    let q = UnitQuaternion::from_rotation_matrix(&r);
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// The rotation nearest to `m` in the Frobenius norm: `U diag(1, 1, det(U V^T)) V^T`.
pub fn project_to_so3(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let mut d = Matrix3::identity();
    d[(2, 2)] = (u * v_t).determinant().signum();
    u * d * v_t
}

/// Angle in radians of the relative rotation `a^T b`, robust near 0 and pi.
pub fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let relative = a.transpose() * b;
    let cos = ((relative.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let skew_part = Vector3::new(
        relative[(2, 1)] - relative[(1, 2)],
        relative[(0, 2)] - relative[(2, 0)],
        relative[(1, 0)] - relative[(0, 1)],
    );
    (skew_part.norm() / 2.0).atan2(cos)
}

/// Angle in radians between two non-zero vectors, accurate for tiny and near-pi angles.
///
/// # Method
/// `theta = atan2(|a x b|, a . b)`. Below `z = |a x b| / (a . b) = 0.01` (0.57 degrees:
/// the angular residuals of triangulated points) the arctangent is its Taylor series
/// `z - z^3/3 + z^5/5 - z^7/7`, whose truncation error is below `z^9 / 9 <= 1.2e-17 z`:
/// within rounding of the library `atan2`, at a fraction of its cost.
pub fn angle_between_vectors(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let (sine, cosine) = (a.cross(b).norm(), a.dot(b));
    if sine <= SERIES_LIMIT * cosine {
        let z = sine / cosine;
        let z2 = z * z;
        z * (1.0 - z2 * (1.0 / 3.0 - z2 * (0.2 - z2 * (1.0 / 7.0))))
    } else {
        sine.atan2(cosine)
    }
}

/// Largest `tan(theta)` for which [`angle_between_vectors`] sums the series.
const SERIES_LIMIT: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_between_vectors_matches_atan2_across_the_series_limit() {
        let a = Vector3::new(0.3, -1.2, 2.0);
        let side = a.cross(&Vector3::new(1.0, 0.0, 0.0)).normalize() * a.norm();
        for k in 0..=2000 {
            // tan(theta) from 1e-12 to 1e-1, through the 0.01 switch.
            let t = 10f64.powf(-12.0 + 11.0 * k as f64 / 2000.0);
            let b: Vector3<f64> = (a + side * t) * 1.7;
            let reference = a.cross(&b).norm().atan2(a.dot(&b));
            let angle = angle_between_vectors(&a, &b);
            assert!(
                (angle - reference).abs() <= 4.0 * f64::EPSILON * reference,
                "tan {t:e}: {angle:e} vs {reference:e}"
            );
        }
        assert_eq!(angle_between_vectors(&a, &a), 0.0);
        assert!((angle_between_vectors(&a, &-a) - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn exp_and_log_are_inverse() {
        for w in [
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(1e-9, 0.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::new(0.0, 0.0, std::f64::consts::PI - 1e-4),
            Vector3::new(-1.0, 2.0, 0.5).normalize() * (std::f64::consts::PI - 1e-7),
        ] {
            assert!((log(&exp(&w)) - w).norm() < 1e-12, "{w}");
        }
        assert!(log(&Matrix3::identity()).norm() == 0.0);
    }

    #[test]
    fn quaternion_round_trip() {
        let r = exp(&Vector3::new(0.4, 0.5, -0.6));
        let [w, x, y, z] = to_quaternion(&r);
        assert!(w >= 0.0);
        assert!((from_quaternion(w, x, y, z) - r).norm() < 1e-14);
        // A quarter turn about z: q = (cos 45, 0, 0, sin 45).
        let q = to_quaternion(&from_axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15);
    }

    /// Rodrigues' formula `R = cos I + sin [a]x + (1 - cos) a a^T` written out.
    fn rodrigues(rotation_vector: &Vector3<f64>) -> Matrix3<f64> {
        let angle = rotation_vector.norm();
        let a = rotation_vector / angle;
        Matrix3::identity() * angle.cos()
            + skew(&a) * angle.sin()
            + a * a.transpose() * (1.0 - angle.cos())
    }

    #[test]
    fn unit_quaternions_match_the_closed_form_and_the_rotation_vector() {
        // q = (cos(t/2), sin(t/2) a) is the rotation by t about a (Hamilton).
        for (axis, angle) in [
            (Vector3::new(1.0, 2.0, -0.5), 0.7),
            (Vector3::new(0.0, 0.0, 1.0), std::f64::consts::FRAC_PI_2),
            (Vector3::new(-0.3, 0.1, 0.9), 3.0),
            (Vector3::new(0.2, -1.0, 0.4), 1e-8),
        ] {
            let a = axis.normalize();
            let (s, c) = (angle / 2.0).sin_cos();
            let q = [c, s * a.x, s * a.y, s * a.z];
            let from_q = from_unit_quaternion(q).unwrap();
            let from_v = from_rotation_vector((a * angle).into()).unwrap();
            assert!(
                (from_q - rodrigues(&(a * angle))).norm() < 1e-15,
                "{axis} {angle}"
            );
            assert!(
                (from_v - rodrigues(&(a * angle))).norm() < 1e-15,
                "{axis} {angle}"
            );
            let negated = from_unit_quaternion(q.map(|x| -x)).unwrap();
            assert!((negated - from_q).norm() < 1e-16);
        }
        // A quarter turn about z maps x to y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let r = from_unit_quaternion([h, 0.0, 0.0, h]).unwrap();
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }

    #[test]
    fn quaternions_off_unit_norm_are_errors_not_normalised() {
        let q = [0.5, 0.5, 0.5, 0.5];
        let within = q.map(|x| x * (1.0 + 0.9e-6));
        assert!(from_unit_quaternion(within).is_ok());
        let r = from_unit_quaternion(within).unwrap();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-15);
        let beyond = q.map(|x| x * (1.0 + 1.1e-6));
        let error = from_unit_quaternion(beyond).unwrap_err();
        assert!(matches!(error, GeometryError::NonUnitQuaternion { .. }));
        assert!(
            error
                .to_string()
                .starts_with("quaternion [w, x, y, z] has norm 1.0000011")
        );
        assert!(from_unit_quaternion([1.0, 0.0, 0.0, 0.0]).is_ok());
        assert!(from_unit_quaternion([0.0; 4]).is_err());
        assert_eq!(
            from_unit_quaternion([f64::NAN, 0.0, 0.0, 1.0]),
            Err(GeometryError::NonFinite {
                field: "quaternion"
            })
        );
        assert_eq!(
            from_rotation_vector([0.0, f64::INFINITY, 0.0]),
            Err(GeometryError::NonFinite {
                field: "rotation_vector"
            })
        );
    }

    #[test]
    fn angles_are_accurate() {
        let a = exp(&Vector3::new(0.1, 0.2, 0.3));
        let b = a * from_axis_angle(&Vector3::new(1.0, 1.0, 0.0), 1e-7);
        assert!((angle_between(&a, &b) - 1e-7).abs() < 1e-15);
        let v = Vector3::new(1.0, 0.0, 0.0);
        assert!((angle_between_vectors(&v, &-v) - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn projection_fixes_reflections_and_noise() {
        let r = exp(&Vector3::new(0.3, 0.1, 0.2));
        let noisy = r + Matrix3::repeat(1e-4);
        let p = project_to_so3(&noisy);
        assert!((p.determinant() - 1.0).abs() < 1e-12);
        assert!((p.transpose() * p - Matrix3::identity()).norm() < 1e-12);
        assert!(angle_between(&p, &r) < 1e-3);
    }
}
