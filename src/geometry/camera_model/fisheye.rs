//! Equidistant fisheye models: COLMAP's OPENCV_FISHEYE (`fx, fy, cx, cy, k1, k2, k3, k4`,
//! OpenCV's `cv::fisheye`), SIMPLE_RADIAL_FISHEYE (`f, cx, cy, k`) and RADIAL_FISHEYE
//! (`f, cx, cy, k1, k2`).
//!
//! A point at angle `theta = atan2(r, z)` off the optical axis (`r = |(x, y)|`) has the ideal
//! fisheye point `m = theta (x, y) / r`; the distortion is radial in `theta`:
//! `m_d = (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) m`, then `pixel = K m_d`
//! (COLMAP `src/colmap/sensor/models.h`, OpenCV's fisheye documentation). COLMAP and OpenCV
//! take `theta = atan(r / z)` for `z > 0` only; here every direction below the valid field's
//! angle (at most 180 degrees) has a pixel and every such pixel a unit bearing.

use nalgebra::{Matrix2x3, Vector2, Vector3};

use super::radial::RadialFactor;

/// Parameter names of OPENCV_FISHEYE, in COLMAP's order.
pub(super) const OPENCV_FISHEYE_PARAMS: &[&str] = &["fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"];
/// Parameter names of SIMPLE_RADIAL_FISHEYE, in COLMAP's order.
pub(super) const SIMPLE_RADIAL_FISHEYE_PARAMS: &[&str] = &["f", "cx", "cy", "k"];
/// Parameter names of RADIAL_FISHEYE, in COLMAP's order.
pub(super) const RADIAL_FISHEYE_PARAMS: &[&str] = &["f", "cx", "cy", "k1", "k2"];

/// The radial factor in `theta^2` of the params after the focal lengths and principal point
/// (`k1, k2, k3, k4`, `k` or `k1, k2`).
pub(super) fn radial_factor(extra_params: &[f64]) -> RadialFactor {
    let k = |i: usize| extra_params.get(i).copied().unwrap_or(0.0);
    RadialFactor::polynomial([k(0), k(1), k(2), k(3)])
}

/// The ideal fisheye point `theta (x, y) / r` of a point in camera coordinates; `None` for
/// the zero vector. On the negative axis (`theta = pi`) it is `(pi, 0)`, outside every
/// valid field.
#[inline]
pub(super) fn ideal_from_cam(point_in_cam: &Vector3<f64>) -> Option<Vector2<f64>> {
    let (x, y, z) = (point_in_cam.x, point_in_cam.y, point_in_cam.z);
    let r = x.hypot(y);
    if r > 0.0 {
        let scale = r.atan2(z) / r;
        Some(Vector2::new(x * scale, y * scale))
    } else if z > 0.0 {
        Some(Vector2::zeros())
    } else if z < 0.0 {
        Some(Vector2::new(std::f64::consts::PI, 0.0))
    } else {
        None
    }
}

/// [`ideal_from_cam`] and its Jacobian `d m / d point_in_cam`.
///
/// # Method
/// With `a = theta / r`, `m = a (x, y)`, `d a / dz = -1 / (r^2 + z^2)` and
/// `d a / d(x, y) = c (x, y)`, `c = (z / (r^2 + z^2) - a) / r^2`. For `z > 0` and
/// `t = r / z < 0.01` the difference cancels, so `c` is summed from its series
/// `(-2/3 + 4/5 t^2 - 6/7 t^4 + 8/9 t^6) / z^3` (truncation below `t^8`).
#[inline]
pub(super) fn ideal_from_cam_with_jacobian(
    point_in_cam: &Vector3<f64>,
) -> Option<(Vector2<f64>, Matrix2x3<f64>)> {
    let (x, y, z) = (point_in_cam.x, point_in_cam.y, point_in_cam.z);
    let m = ideal_from_cam(point_in_cam)?;
    let r = x.hypot(y);
    let (r2, big_r2) = (r * r, r * r + z * z);
    let a = if r > 0.0 { r.atan2(z) / r } else { 1.0 / z };
    let c = if z > 0.0 && r < 0.01 * z {
        let t2 = r2 / (z * z);
        (-2.0 / 3.0 + t2 * (0.8 - t2 * (6.0 / 7.0 - t2 * (8.0 / 9.0)))) / (z * z * z)
    } else {
        (z / big_r2 - a) / r2
    };
    let jacobian = Matrix2x3::new(
        a + c * x * x,
        c * x * y,
        -x / big_r2,
        c * x * y,
        a + c * y * y,
        -y / big_r2,
    );
    Some((m, jacobian))
}

/// The unit bearing `(sin(theta) m / theta, cos(theta))` of an ideal fisheye point,
/// `theta = |m|`.
#[inline]
pub(super) fn bearing_from_ideal(m: &Vector2<f64>) -> Vector3<f64> {
    let theta = m.norm();
    let (sin, cos) = theta.sin_cos();
    // sin(theta) / theta, by its series where the quotient loses digits.
    let sinc = if theta < 1e-4 {
        1.0 - theta * theta / 6.0
    } else {
        sin / theta
    };
    Vector3::new(m.x * sinc, m.y * sinc, cos)
}

/// `tan(theta) / theta` for `theta = |m| < pi / 2`: maps the ideal fisheye point to the
/// normalised image point `(x / z, y / z)`.
#[inline]
pub(super) fn normalized_scale(theta: f64) -> f64 {
    if theta < 1e-4 {
        1.0 + theta * theta / 3.0
    } else {
        theta.tan() / theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_points_and_bearings_are_inverse_over_the_whole_sphere() {
        for (x, y, z) in [
            (0.3, -0.2, 1.0),
            (1e-12, 0.0, 1.0),
            (2.0, 1.0, -0.5),
            (0.0, 1.0, 0.0),
            (1e-9, -1e-9, -1.0),
        ] {
            let p = Vector3::new(x, y, z);
            let m = ideal_from_cam(&p).unwrap();
            let b = bearing_from_ideal(&m);
            assert!((b - p.normalize()).norm() < 1e-15, "{p}: {b}");
        }
        assert_eq!(ideal_from_cam(&Vector3::zeros()), None);
    }

    #[test]
    fn the_ideal_point_jacobian_matches_finite_differences() {
        for (x, y, z) in [
            (0.3, -0.2, 1.0),
            (1e-3, 2e-3, 1.0),
            (2e-9, -1e-9, 0.5),
            (0.0, 0.0, 2.0),
            (2.0, 1.0, -0.5),
            (1.0, 0.2, 0.0),
        ] {
            let p = Vector3::new(x, y, z);
            let (m, jacobian) = ideal_from_cam_with_jacobian(&p).unwrap();
            assert_eq!(m, ideal_from_cam(&p).unwrap());
            let h = 1e-6;
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                let numeric = (ideal_from_cam(&(p + e)).unwrap()
                    - ideal_from_cam(&(p - e)).unwrap())
                    / (2.0 * h);
                let error = (jacobian.column(j) - numeric).norm();
                assert!(
                    error < 1e-8 * (1.0 + numeric.norm()),
                    "{p} column {j}: {error:e}"
                );
            }
        }
        assert_eq!(
            ideal_from_cam(&Vector3::new(0.0, 0.0, -2.0)),
            Some(Vector2::new(std::f64::consts::PI, 0.0))
        );
    }
}
