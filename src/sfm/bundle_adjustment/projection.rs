//! The reprojection residual of one observation and its analytic Jacobians.
//!
//! With `p = R (X - c)` the point in camera coordinates, `d(p)` the distorted normalised
//! image point of the camera's lens model and `K = [[fx, s, cx], [0, fy, cy]]`:
//! `pixel = K [d; 1]`, `residual = pixel - observed`. Derivatives:
//! - point: `d pixel / d X = K2 (d d / d p) R`, `K2 = [[fx, s], [0, fy]]`;
//! - rotation, perturbed on the left (`R <- exp([w]x) R`): `d p / d w = -[p]x`;
//! - centre: `d p / d c = -R`;
//! - intrinsics: `d pixel / d fx = (d_x, 0)`, `/ d fy = (0, d_y)`, `/ d cx = (1, 0)`,
//!   `/ d cy = (0, 1)`.
//!
//! A pinhole model (no lens) takes `d = (p_x / p_z, p_y / p_z)` for any `p_z != 0`, so a
//! point that crosses behind a camera keeps a finite, smooth cost and is reported rather
//! than rejected. A lens model evaluates `d` through
//! [`CameraModel::img_from_cam_with_jacobian`] with the model's own `K0`, then
//! `d = K0^-1 pixel0`: the distortion stays the model's while `K` moves.

use nalgebra::{Matrix2, Matrix2x3, Vector2, Vector3};

use super::parametrization::{CameraJacobian, CameraParameters};
use crate::geometry::rotation::skew;
use crate::geometry::{CameraModel, Intrinsics};

/// `d` and `d d / d p` for a point in camera coordinates, `None` where it does not project.
#[inline]
fn distorted_normalized(
    model: &CameraModel,
    point_in_cam: &Vector3<f64>,
) -> Option<(Vector2<f64>, Matrix2x3<f64>)> {
    if model.is_pinhole() {
        let z = point_in_cam.z;
        if z == 0.0 {
            return None;
        }
        let inv_z = 1.0 / z;
        let (mx, my) = (point_in_cam.x * inv_z, point_in_cam.y * inv_z);
        let jacobian = Matrix2x3::new(inv_z, 0.0, -mx * inv_z, 0.0, inv_z, -my * inv_z);
        return Some((Vector2::new(mx, my), jacobian));
    }
    let (pixel, jacobian) = model.img_from_cam_with_jacobian(point_in_cam).ok()?;
    let k0 = model.intrinsics();
    let k0_inverse = Matrix2::new(1.0 / k0.fx, -k0.skew / (k0.fx * k0.fy), 0.0, 1.0 / k0.fy);
    Some((unapply_k(k0, &pixel), k0_inverse * jacobian))
}

/// `K^-1 pixel` (first two entries).
#[inline]
fn unapply_k(k: &Intrinsics, pixel: &Vector2<f64>) -> Vector2<f64> {
    let y = (pixel.y - k.cy) / k.fy;
    Vector2::new((pixel.x - k.cx - k.skew * y) / k.fx, y)
}

/// `K [d; 1]` (first two entries).
#[inline]
fn apply_k(k: &Intrinsics, d: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(k.fx * d.x + k.skew * d.y + k.cx, k.fy * d.y + k.cy)
}

/// The residual `pixel - observed`, `None` where the point does not project.
#[inline]
pub(crate) fn residual(
    model: &CameraModel,
    camera: &CameraParameters,
    point_in_world: &Vector3<f64>,
    observed: &Vector2<f64>,
) -> Option<Vector2<f64>> {
    let point_in_cam = camera.cam_from_world * (point_in_world - camera.center_in_world);
    let d = if model.is_pinhole() {
        let z = point_in_cam.z;
        if z == 0.0 {
            return None;
        }
        Vector2::new(point_in_cam.x / z, point_in_cam.y / z)
    } else {
        unapply_k(model.intrinsics(), &model.img_from_cam(&point_in_cam).ok()?)
    };
    let residual = apply_k(&camera.intrinsics, &d) - observed;
    residual.iter().all(|r| r.is_finite()).then_some(residual)
}

/// The residual, its Jacobian with respect to the camera's full local tangent and with
/// respect to the point, `None` where the point does not project.
#[inline]
pub(crate) fn linearize(
    model: &CameraModel,
    camera: &CameraParameters,
    point_in_world: &Vector3<f64>,
    observed: &Vector2<f64>,
) -> Option<(Vector2<f64>, CameraJacobian, Matrix2x3<f64>)> {
    let rotation = &camera.cam_from_world;
    let point_in_cam = rotation * (point_in_world - camera.center_in_world);
    let (d, d_from_cam) = distorted_normalized(model, &point_in_cam)?;
    let k = &camera.intrinsics;
    let residual = apply_k(k, &d) - observed;
    let pixel_from_cam = Matrix2::new(k.fx, k.skew, 0.0, k.fy) * d_from_cam;
    let point = pixel_from_cam * rotation;
    let by_rotation = -(pixel_from_cam * skew(&point_in_cam));
    let mut camera_jacobian = CameraJacobian::zeros();
    camera_jacobian
        .fixed_view_mut::<2, 3>(0, 0)
        .copy_from(&by_rotation);
    camera_jacobian
        .fixed_view_mut::<2, 3>(0, 3)
        .copy_from(&(-point));
    camera_jacobian[(0, 6)] = d.x;
    camera_jacobian[(1, 7)] = d.y;
    camera_jacobian[(0, 8)] = 1.0;
    camera_jacobian[(1, 9)] = 1.0;
    let finite = all_finite(residual.as_slice())
        & all_finite(camera_jacobian.as_slice())
        & all_finite(point.as_slice());
    finite.then_some((residual, camera_jacobian, point))
}

/// Whether every value is finite, without a branch per value.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |all, v| all & v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::super::parametrization::Parametrization;
    use super::super::{IntrinsicsRefinement, RefinedIntrinsics};
    use super::*;
    use crate::geometry::{LensCamera, Pose, rotation};

    fn cameras() -> Vec<LensCamera> {
        let models = [
            CameraModel::from_intrinsics(Intrinsics {
                skew: 0.8,
                ..Intrinsics::new(800.0, 780.0, 320.0, 240.0)
            })
            .unwrap(),
            CameraModel::from_colmap(
                "OPENCV",
                &[700.0, 710.0, 330.0, 250.0, -0.2, 0.05, 0.001, -0.0005],
                640,
                480,
            )
            .unwrap(),
            CameraModel::from_colmap("SIMPLE_RADIAL", &[650.0, 300.0, 230.0, 0.08], 640, 480)
                .unwrap(),
        ];
        let centers = [
            Vector3::new(0.0, 0.0, -5.0),
            Vector3::new(1.2, -0.3, -4.8),
            Vector3::new(-0.9, 0.4, -5.3),
        ];
        models
            .iter()
            .zip(centers)
            .enumerate()
            .map(|(i, (model, center))| {
                let r = rotation::exp(&Vector3::new(0.05 * i as f64, -0.1, 0.02 * i as f64));
                LensCamera::new(*model, Pose::from_center(r, center)).unwrap()
            })
            .collect()
    }

    /// Central differences of the residual through the retraction, step `h` per parameter,
    /// against the analytic Jacobians reduced to the free parameters.
    #[test]
    fn jacobians_match_central_differences_for_poses_points_and_intrinsics() {
        let cameras = cameras();
        let parameters: Vec<CameraParameters> = cameras.iter().map(CameraParameters::of).collect();
        let refinements = [
            IntrinsicsRefinement::Fixed,
            IntrinsicsRefinement::All(RefinedIntrinsics::ALL),
            IntrinsicsRefinement::PerCamera(vec![
                RefinedIntrinsics {
                    focal: true,
                    principal_point: false,
                },
                RefinedIntrinsics::default(),
                RefinedIntrinsics {
                    focal: false,
                    principal_point: true,
                },
            ]),
        ];
        let point = Vector3::new(0.3, -0.2, 0.4);
        let observed = Vector2::new(300.0, 200.0);
        for refinement in &refinements {
            let parametrization = Parametrization::new(&cameras, &parameters, refinement);
            for (index, camera) in cameras.iter().enumerate() {
                let model = camera.model();
                let current = &parameters[index];
                let (residual0, full, by_point) =
                    linearize(model, current, &point, &observed).unwrap();
                assert_eq!(
                    residual0,
                    residual(model, current, &point, &observed).unwrap()
                );
                let reduced = parametrization.reduce(index, current, &full);
                let layout = parametrization.layouts[index];
                for column in 0..layout.count {
                    let h = 1e-6;
                    let mut step = vec![0.0; parametrization.camera_parameters];
                    let at = |sign: f64, step: &mut Vec<f64>| {
                        step[layout.offset + column] = sign * h;
                        let moved = parametrization.retract(index, current, step).unwrap();
                        residual(model, &moved, &point, &observed).unwrap()
                    };
                    let numeric = (at(1.0, &mut step) - at(-1.0, &mut step)) / (2.0 * h);
                    let analytic = reduced.column(column);
                    assert!(
                        (numeric - analytic).norm() <= 1e-6 * analytic.norm().max(1.0),
                        "camera {index} column {column}: {numeric} vs {analytic}"
                    );
                }
                for axis in 0..3 {
                    let h = 1e-7;
                    let shifted = |sign: f64| {
                        let mut moved = point;
                        moved[axis] += sign * h;
                        residual(model, current, &moved, &observed).unwrap()
                    };
                    let numeric = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
                    let analytic = by_point.column(axis);
                    assert!(
                        (numeric - analytic).norm() <= 1e-6 * analytic.norm(),
                        "camera {index} point axis {axis}: {numeric} vs {analytic}"
                    );
                }
            }
        }
    }
}
