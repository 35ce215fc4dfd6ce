use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::two_view::{check_baseline, point_from_coplanar_rays};
use super::{Estimate, Method, RelativeRays, TriangulationError, Triangulator, View};
use crate::geometry::{Camera, rotation::skew};

/// Lindstrom's niter2: two closed-form iterations towards the pair of points that satisfies
/// the epipolar constraint with the least squared pixel displacement (the L2 optimum).
///
/// # Method
/// Coordinates: `y_i = (u_i - c_i) / s` (pixels relative to the principal point, one common
/// scale `s` = the mean focal length), so `y_i = M_i x_i` with `x_i` the normalised
/// coordinates and `M_i = [[fx/s, skew/s, 0], [0, fy/s, 0], [0, 0, 1]]`; squared distances
/// in `y` are squared pixel distances over `s^2`. With `E = [t01]x R01` (`x1^T E x0 = 0`)
/// the constraint is `y1^T G y0 = 0`, `G = M1^-T E M0^-1` (`G = E` when `fx = fy = s` and
/// skew is 0). In Lindstrom's convention `x^T G x' = 0` we take `x = y1`, `x' = y0`.
/// `S = [[1,0,0],[0,1,0]]`, `G~ = G[0:2, 0:2]`:
/// 1. `n = S G x'`, `n' = S G^T x`
/// 2. `a = n^T G~ n'`, `b = (n.n + n'.n') / 2`, `c = x^T G x'`, `d = sqrt(b^2 - a c)`,
///    `l = c / (b + d)`
/// 3. `dx = l n`, `dx' = l n'`; `n = n - G~ dx'`, `n' = n' - G~^T dx`
/// 4. `l = l 2 d / (n.n + n'.n')`
/// 5. `x^ = x - S^T (l n)`, `x'^ = x' - S^T (l n')`.
///
/// The corrected points are mapped back to rays (`M_i^-1`, then `R01` for view 0) and
/// intersected with Lee & Civera's eq. (11), then mapped to the world by `R1^T (X - t1)`.
///
/// # Reference
/// P. Lindstrom, "Triangulation made easy", CVPR 2010, algorithm niter2; Lee & Civera,
/// ICCV 2019, eq. (11) for the intersection.
///
/// # Degenerate cases
/// Coincident centres: [`TriangulationError::Degenerate`] (no epipolar geometry). Both
/// observations at the epipoles (`b + d = 0` with a non-zero residual):
/// [`TriangulationError::Degenerate`]. Parallel corrected rays (a point at infinity):
/// [`TriangulationError::ParallelRays`]. No epipole is computed, so sideways motion
/// (epipoles at infinity) needs no special case. A point behind a camera is returned (the
/// diagnostics flag it).
#[derive(Debug, Clone, Copy, Default)]
pub struct Lindstrom;

impl Triangulator for Lindstrom {
    fn method(&self) -> Method {
        Method::Lindstrom
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let (c0, c1) = (views[0].camera, views[1].camera);
        let (p0, p1) = (c0.cam_from_world(), c1.cam_from_world());
        let r01 = p1.rotation * p0.rotation.transpose();
        let t01 = p1.translation - r01 * p0.translation;
        check_baseline(&t01, views)?;
        let (k0, k1) = (c0.intrinsics(), c1.intrinsics());
        let s = 0.25 * (k0.fx + k0.fy + k1.fx + k1.fy);
        let (m0_inv, m1_inv) = (scaled_k_inv(c0, s), scaled_k_inv(c1, s));
        let g = m1_inv.transpose() * skew(&t01) * r01 * m0_inv;
        let y0 = Vector3::new(
            (views[0].pixel.x - k0.cx) / s,
            (views[0].pixel.y - k0.cy) / s,
            1.0,
        );
        let y1 = Vector3::new(
            (views[1].pixel.x - k1.cx) / s,
            (views[1].pixel.y - k1.cy) / s,
            1.0,
        );
        let (y1_hat, y0_hat) = niter2(&g, &y1, &y0)?;
        let m0 = r01 * (m0_inv * y0_hat);
        let m1 = m1_inv * y1_hat;
        let (point_in_cam1, _, _) = point_from_coplanar_rays(&t01, &m0, &m1)?;
        Ok(Estimate::converged(RelativeRays::to_world(
            views,
            &point_in_cam1,
        )))
    }
}

/// `M^-1` for `M = [[fx/s, skew/s, 0], [0, fy/s, 0], [0, 0, 1]]`.
fn scaled_k_inv(camera: &Camera, s: f64) -> Matrix3<f64> {
    let k = camera.intrinsics();
    let (a, b, d) = (k.fx / s, k.skew / s, k.fy / s);
    Matrix3::new(1.0 / a, -b / (a * d), 0.0, 0.0, 1.0 / d, 0.0, 0.0, 0.0, 1.0)
}

/// niter2 for `x^T e x' = 0`: returns the corrected `(x^, x'^)`.
fn niter2(
    e: &Matrix3<f64>,
    x: &Vector3<f64>,
    x_prime: &Vector3<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>), TriangulationError> {
    let e_tilde: Matrix2<f64> = e.fixed_view::<2, 2>(0, 0).into_owned();
    let e_xp = e * x_prime;
    let mut n: Vector2<f64> = e_xp.xy();
    let mut n_prime: Vector2<f64> = (e.transpose() * x).xy();
    let a = n.dot(&(e_tilde * n_prime));
    let b = 0.5 * (n.norm_squared() + n_prime.norm_squared());
    let c = x.dot(&e_xp);
    let d = (b * b - a * c).max(0.0).sqrt();
    if !(b + d > 0.0) {
        return if c == 0.0 {
            Ok((*x, *x_prime))
        } else {
            Err(TriangulationError::Degenerate {
                reason: "both observations at their epipoles",
            })
        };
    }
    let mut l = c / (b + d);
    let dx = n * l;
    let dx_prime = n_prime * l;
    n -= e_tilde * dx_prime;
    n_prime -= e_tilde.transpose() * dx;
    let norms = n.norm_squared() + n_prime.norm_squared();
    if !(norms > 0.0) {
        return Err(TriangulationError::Degenerate {
            reason: "both observations at their epipoles",
        });
    }
    l *= 2.0 * d / norms;
    let x_hat = x - Vector3::new(l * n.x, l * n.y, 0.0);
    let x_prime_hat = x_prime - Vector3::new(l * n_prime.x, l * n_prime.y, 0.0);
    Ok((x_hat, x_prime_hat))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn niter2_lands_on_the_epipolar_constraint() {
        // Exact correspondence (point (0.3, -0.2, 4) in camera 0), then a 1e-3 offset
        // (about 1 px at f = 1000) in both points.
        let r = crate::geometry::rotation::exp(&Vector3::new(0.1, -0.2, 0.05));
        let t = Vector3::new(1.0, 0.3, -0.2);
        let e = skew(&t) * r;
        let point_in_cam0 = Vector3::new(0.3, -0.2, 4.0);
        let point_in_cam1 = r * point_in_cam0 + t;
        let x = point_in_cam1 / point_in_cam1.z + Vector3::new(1e-3, -7e-4, 0.0);
        let x_prime = point_in_cam0 / point_in_cam0.z + Vector3::new(-5e-4, 9e-4, 0.0);
        let before = x.dot(&(e * x_prime)).abs();
        let (x_hat, x_prime_hat) = niter2(&e, &x, &x_prime).unwrap();
        let after = x_hat.dot(&(e * x_prime_hat)).abs();
        assert!(
            before > 1e-4 && after < 1e-12 * before.max(1.0),
            "{before:e} -> {after:e}"
        );
    }
}
