//! Epipolar geometry of two known cameras: the fundamental matrix and the Sampson residual.

use nalgebra::{Matrix3, Vector3};

use crate::geometry::Camera;

/// Fundamental matrix `F` with `x2^T F x1 = 0` for pixels `x1` in camera 1 and `x2` in camera 2.
///
/// # Method
/// The relative pose is `R21 = R2 R1^T`, `t21 = t2 - R21 t1`; the essential matrix is
/// `E = [t21]x R21` and `F = K2^-T E K1^-1`. `F` is scaled to unit Frobenius norm.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., eq. (9.2) and result 9.19.
///
/// # Degenerate cases
/// Coincident centres (`t21 = 0`) give `F = 0` and `None`.
pub fn fundamental_from_cameras(camera1: &Camera, camera2: &Camera) -> Option<Matrix3<f64>> {
    let cam2_from_cam1 = camera2
        .cam_from_world()
        .compose(&camera1.cam_from_world().inverse());
    let essential = cam2_from_cam1.translation.cross_matrix() * cam2_from_cam1.rotation;
    let fundamental = camera2.k_inv().transpose() * essential * camera1.k_inv();
    let norm = fundamental.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    Some(fundamental / norm)
}

/// Signed Sampson residual (pixels) of the correspondence `x1 <-> x2` under `F`.
///
/// # Method
/// With `e = x2^T F x1` (homogeneous pixels), the first-order geometric error is
/// `r = e / sqrt((F x1)_1^2 + (F x1)_2^2 + (F^T x2)_1^2 + (F^T x2)_2^2)`: the distance in
/// the joint 4-D pixel space from the correspondence to the epipolar variety, to first
/// order. Under isotropic pixel noise of std `s` on each of the four coordinates, `r` is
/// approximately `N(0, s^2)`.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 11.4.3, eq. (11.9).
///
/// # Degenerate cases
/// A correspondence at both epipoles has a zero denominator; the residual is then `0`
/// when `e = 0` and infinite otherwise (never NaN).
pub fn sampson_residual(fundamental: &Matrix3<f64>, x1: [f64; 2], x2: [f64; 2]) -> f64 {
    let p1 = Vector3::new(x1[0], x1[1], 1.0);
    let p2 = Vector3::new(x2[0], x2[1], 1.0);
    let f_p1 = fundamental * p1;
    let ft_p2 = fundamental.transpose() * p2;
    let algebraic = p2.dot(&f_p1);
    let denom = (f_p1.x * f_p1.x + f_p1.y * f_p1.y + ft_p2.x * ft_p2.x + ft_p2.y * ft_p2.y).sqrt();
    if denom > 0.0 {
        algebraic / denom
    } else if algebraic == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Intrinsics, Pose, rotation};
    use nalgebra::Vector2;

    fn camera(axis_angle: Vector3<f64>, center: Vector3<f64>) -> Camera {
        Camera::new(
            Intrinsics::new(800.0, 820.0, 320.0, 240.0),
            Pose::from_center(rotation::exp(&axis_angle), center),
        )
        .unwrap()
    }

    fn pixel(camera: &Camera, point: &Vector3<f64>) -> [f64; 2] {
        let p: Vector2<f64> = camera.project(point).unwrap();
        [p.x, p.y]
    }

    #[test]
    fn exact_projections_have_zero_sampson_residual() {
        let c1 = camera(
            Vector3::new(0.01, -0.02, 0.03),
            Vector3::new(0.0, 0.0, -5.0),
        );
        let c2 = camera(Vector3::new(-0.05, 0.2, 0.0), Vector3::new(1.0, 0.1, -5.0));
        let f = fundamental_from_cameras(&c1, &c2).unwrap();
        for point in [
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(-0.5, 0.4, 1.0),
            Vector3::new(0.7, -0.3, -0.2),
        ] {
            let r = sampson_residual(&f, pixel(&c1, &point), pixel(&c2, &point));
            assert!(r.abs() < 1e-9, "residual {r}");
        }
    }

    /// A displacement `d` of `x2` along the normal of its epipolar line changes the
    /// residual by about `d` times the share of the gradient carried by image 2.
    #[test]
    fn sampson_residual_matches_the_geometric_distance_to_first_order() {
        let c1 = camera(Vector3::zeros(), Vector3::new(0.0, 0.0, -5.0));
        let c2 = camera(Vector3::new(0.0, 0.1, 0.0), Vector3::new(1.0, 0.0, -5.0));
        let f = fundamental_from_cameras(&c1, &c2).unwrap();
        let point = Vector3::new(0.2, -0.1, 0.5);
        let x1 = pixel(&c1, &point);
        let x2 = pixel(&c2, &point);
        let line = f * Vector3::new(x1[0], x1[1], 1.0);
        let ft_x2 = f.transpose() * Vector3::new(x2[0], x2[1], 1.0);
        let g2 = line.x.hypot(line.y);
        let g1 = ft_x2.x.hypot(ft_x2.y);
        let d = 0.5;
        let moved = [x2[0] + d * line.x / g2, x2[1] + d * line.y / g2];
        let expected = d * g2 / (g1 * g1 + g2 * g2).sqrt();
        let r = sampson_residual(&f, x1, moved);
        assert!(
            (r - expected).abs() < 1e-6,
            "residual {r}, expected {expected}"
        );
    }
}
