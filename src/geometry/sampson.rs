//! The Sampson residual of a pixel correspondence under a fundamental matrix.

use nalgebra::{Matrix3, Vector2, Vector3};

/// Signed Sampson residual, in pixels, of the correspondence `x0 <-> x1` under the
/// fundamental matrix `F` with `x1^T F x0 = 0`: `x0` is the pixel in the first image, `x1`
/// the pixel in the second. Its absolute value is the Sampson error.
///
/// # Method
/// With `e = x1^T F x0` on homogeneous pixels `[u, v, 1]`,
/// `r = e / sqrt((F x0)_1^2 + (F x0)_2^2 + (F^T x1)_1^2 + (F^T x1)_2^2)`: the first-order
/// distance, in the joint 4-D pixel space, from the correspondence to the epipolar variety.
/// Under isotropic pixel noise of std `s` on each of the four coordinates, `r` is
/// approximately `N(0, s^2)`.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 11.4.3, eq. (11.9).
///
/// # Degenerate cases
/// Both pixels at their epipoles (a zero gradient): `0` when `e = 0`, `+infinity`
/// otherwise (never NaN for a finite `F` and finite pixels).
pub fn sampson_residual(
    fundamental: &Matrix3<f64>,
    x0: impl Into<Vector2<f64>>,
    x1: impl Into<Vector2<f64>>,
) -> f64 {
    let (x0, x1) = (x0.into(), x1.into());
    let h0 = Vector3::new(x0.x, x0.y, 1.0);
    let h1 = Vector3::new(x1.x, x1.y, 1.0);
    let f_h0 = fundamental * h0;
    let ft_h1 = fundamental.transpose() * h1;
    let algebraic = h1.dot(&f_h0);
    let gradient = f_h0.x * f_h0.x + f_h0.y * f_h0.y + ft_h1.x * ft_h1.x + ft_h1.y * ft_h1.y;
    let norm = gradient.sqrt();
    if norm > 0.0 {
        algebraic / norm
    } else if algebraic == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics, Pose, rotation};

    /// `F = K1^-T [t]x R K0^-1` of camera 1 relative to camera 0 (`x_cam1 = R x_cam0 + t`).
    fn fundamental(c0: &Camera, c1: &Camera) -> Matrix3<f64> {
        let relative = c1.cam_from_world().compose(&c0.cam_from_world().inverse());
        let essential = relative.translation.cross_matrix() * relative.rotation;
        c1.k_inv().transpose() * essential * c0.k_inv()
    }

    fn cameras() -> (Camera, Camera) {
        let k = Intrinsics::new(800.0, 820.0, 320.0, 240.0);
        let c0 = Camera::new(
            k,
            Pose::from_center(Matrix3::identity(), Vector3::new(0.0, 0.0, -5.0)),
        );
        let c1 = Camera::new(
            k,
            Pose::from_center(
                rotation::exp(&Vector3::new(0.0, 0.1, 0.0)),
                Vector3::new(1.0, 0.0, -5.0),
            ),
        );
        (c0.unwrap(), c1.unwrap())
    }

    #[test]
    fn exact_projections_have_zero_residual_and_the_sign_follows_the_constraint() {
        let (c0, c1) = cameras();
        let f = fundamental(&c0, &c1);
        let point = Vector3::new(0.2, -0.1, 0.5);
        let (x0, x1) = (c0.project(&point).unwrap(), c1.project(&point).unwrap());
        assert!(sampson_residual(&f, x0, x1).abs() < 1e-9);
        // Arrays and vectors are the same pixels.
        assert_eq!(
            sampson_residual(&f, [x0.x, x0.y], [x1.x, x1.y]),
            sampson_residual(&f, x0, x1)
        );
        let line = f * Vector3::new(x0.x, x0.y, 1.0);
        let normal = Vector2::new(line.x, line.y).normalize();
        assert!(sampson_residual(&f, x0, x1 + normal) > 0.0);
        assert!(sampson_residual(&f, x0, x1 - normal) < 0.0);
    }

    /// A displacement `d` of `x1` along the normal of its epipolar line changes the
    /// residual by about `d` times the share of the gradient carried by image 1.
    #[test]
    fn the_residual_matches_the_geometric_distance_to_first_order() {
        let (c0, c1) = cameras();
        let f = fundamental(&c0, &c1);
        let point = Vector3::new(0.2, -0.1, 0.5);
        let (x0, x1) = (c0.project(&point).unwrap(), c1.project(&point).unwrap());
        let line = f * Vector3::new(x0.x, x0.y, 1.0);
        let ft_x1 = f.transpose() * Vector3::new(x1.x, x1.y, 1.0);
        let g1 = line.x.hypot(line.y);
        let g0 = ft_x1.x.hypot(ft_x1.y);
        let d = 0.5;
        let moved = x1 + Vector2::new(line.x, line.y) * (d / g1);
        let expected = d * g1 / (g0 * g0 + g1 * g1).sqrt();
        let r = sampson_residual(&f, x0, moved);
        assert!(
            (r - expected).abs() < 1e-6,
            "residual {r}, expected {expected}"
        );
    }

    #[test]
    fn a_vanishing_gradient_gives_zero_or_infinity_never_nan() {
        // F maps every pixel to the line at infinity: the gradient vanishes everywhere.
        let f = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert_eq!(sampson_residual(&f, [1.0, 2.0], [3.0, 4.0]), f64::INFINITY);
        assert_eq!(
            sampson_residual(&Matrix3::zeros(), [1.0, 2.0], [3.0, 4.0]),
            0.0
        );
    }
}
