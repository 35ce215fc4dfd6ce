//! Epipolar geometry of two known cameras: their fundamental matrix (matches are checked
//! against it with [`crate::geometry::sampson_residual`]).

use nalgebra::Matrix3;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Intrinsics, Pose, rotation, sampson_residual};
    use nalgebra::{Vector2, Vector3};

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
}
