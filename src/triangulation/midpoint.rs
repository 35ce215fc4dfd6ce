use nalgebra::{Matrix3, Vector2, Vector3};

use super::centres::{COINCIDENT, COINCIDENT_CENTRES, check_distinct_centres};
use super::triangulator::{checked_estimate, finite, finite_pixel};
use super::{Estimate, Method, TriangulationError, Triangulator, View};
use crate::geometry::Camera;

/// Mid-point triangulation: the point nearest, in the least-squares sense, to every ray.
///
/// # Method
/// Minimises `sum_i |(I - d_i d_i^T)(X - c_i)|^2` over `X`, with `c_i` the centre and `d_i`
/// the unit world direction of ray `i`. The normal equations are
/// `(sum_i A_i) X = sum_i A_i c_i` with `A_i = I - d_i d_i^T`, a 3x3 symmetric solve.
/// For two views this is the midpoint of the common perpendicular of the two rays.
///
/// # Reference
/// Nasiri, Hosseini, Moradi, eq. (2); Hartley & Sturm, "Triangulation", CVIU 1997, 5.3.
///
/// # Degenerate cases
/// All rays parallel (or coincident centres on one line of sight): the system is singular,
/// `det(sum A_i) <= 1e-15 tr(sum A_i)^3` (a parallax of about 1e-7 rad), giving
/// [`TriangulationError::ParallelRays`]. Every centre coincident: no baseline,
/// [`TriangulationError::Degenerate`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Midpoint;

impl Triangulator for Midpoint {
    fn method(&self) -> Method {
        Method::Midpoint
    }

    /// Two views go straight to [`Midpoint::triangulate_pair`] (the same checks, in the same
    /// order, without the generic loops); more views to [`checked_estimate`].
    fn triangulate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        match views {
            [v0, v1] => Self::triangulate_pair((v0.camera, &v0.pixel), (v1.camera, &v1.pixel)),
            _ => checked_estimate(self, views),
        }
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        if let [v0, v1] = views {
            return two_rays((v0.camera, &v0.pixel), (v1.camera, &v1.pixel))
                .map(Estimate::converged);
        }
        n_rays(views).map(Estimate::converged)
    }
}

/// The N-view mid-point: the 3x3 normal equations of the module's cost.
fn n_rays(views: &[View<'_>]) -> Result<Vector3<f64>, TriangulationError> {
    check_distinct_centres(views)?;
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for view in views {
        let d = view.camera.direction_in_world(&view.pixel);
        let a_i = Matrix3::identity() - d * d.transpose();
        b += a_i * view.camera.center();
        a += a_i;
    }
    solve_normal_equations(&a, &b)
}

impl Midpoint {
    /// The two-view mid-point straight from two cameras and their pixels: the checks of
    /// [`Triangulator::triangulate`] (finite pixels, distinct centres, finite result) and
    /// the closed form of [`two_rays`], without building [`View`]s (the batch's lean path).
    /// Bit for bit the result of `Midpoint.triangulate` on the two views.
    #[inline(always)]
    pub(crate) fn triangulate_pair(
        first: (&Camera, &Vector2<f64>),
        second: (&Camera, &Vector2<f64>),
    ) -> Result<Estimate, TriangulationError> {
        if let Some(view) = [first.1, second.1].iter().position(|p| !finite_pixel(p)) {
            return Err(TriangulationError::NonFiniteInput { view });
        }
        finite(two_rays(first, second).map(Estimate::converged)?)
    }
}

/// The two-view mid-point in closed form (same result as the 3x3 solve, fewer flops).
///
/// # Method
/// Rays `c0 + s d0` and `c1 + u d1` (directions not normalised), `w = c0 - c1`:
/// `a = d0.d0, b = d0.d1, c = d1.d1, p = d0.w, q = d1.w, D = a c - b^2 = |d0 x d1|^2`,
/// `s = (b q - c p) / D`, `u = (a q - b p) / D`, `X = (c0 + s d0 + c1 + u d1) / 2`.
/// Parallel when `D <= 3.2e-14 a c`, the N-view test `det <= 1e-15 tr^3` for two rays.
/// Coincident centres when `|w|^2 <= 1e-24 max(|c0|^2, |c1|^2)`, the test of
/// [`check_distinct_centres`] for two views, on the `w` the closed form needs anyway.
#[inline(always)]
fn two_rays(
    (camera0, pixel0): (&Camera, &Vector2<f64>),
    (camera1, pixel1): (&Camera, &Vector2<f64>),
) -> Result<Vector3<f64>, TriangulationError> {
    let (c0, c1) = (camera0.center(), camera1.center());
    let w = c0 - c1;
    let scale = camera0
        .center_norm_squared()
        .max(camera1.center_norm_squared());
    if !(w.norm_squared() > COINCIDENT_CENTRES * COINCIDENT_CENTRES * scale) {
        return Err(COINCIDENT);
    }
    let d0 = camera0.unnormalised_direction_in_world(pixel0);
    let d1 = camera1.unnormalised_direction_in_world(pixel1);
    let (a, b, c) = (d0.dot(&d0), d0.dot(&d1), d1.dot(&d1));
    let (p, q) = (d0.dot(&w), d1.dot(&w));
    let det = d0.cross(&d1).norm_squared();
    if !(det > 3.2e-14 * a * c) {
        return Err(TriangulationError::ParallelRays);
    }
    let s = (b * q - c * p) / det;
    let u = (a * q - b * p) / det;
    Ok((c0 + d0 * s + c1 + d1 * u) * 0.5)
}

/// Solves `A X = b` for a symmetric positive semi-definite `A = sum_i w_i (I - d_i d_i^T)`,
/// reporting parallel rays when `A` is numerically singular.
pub(crate) fn solve_normal_equations(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
) -> Result<Vector3<f64>, TriangulationError> {
    let det = a.determinant();
    let trace = a.trace();
    if !(det > 1e-15 * trace * trace * trace) {
        return Err(TriangulationError::ParallelRays);
    }
    let inverse = a.try_inverse().ok_or(TriangulationError::ParallelRays)?;
    Ok(inverse * b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Intrinsics, Pose};

    fn camera_at(center: Vector3<f64>) -> Camera {
        Camera::look_at(
            Intrinsics::new(300.0, 300.0, 320.0, 240.0),
            center,
            Vector3::zeros(),
            Vector3::z(),
        )
        .unwrap()
    }

    #[test]
    fn midpoint_of_two_skew_rays_is_the_midpoint_of_their_common_perpendicular() {
        // Ray 0 along x through (0, 0, -1); ray 1 along y through (0, 0, 1): the common
        // perpendicular is the z axis between z = -1 and z = 1, so the midpoint is 0.
        let k = Intrinsics::new(100.0, 100.0, 0.0, 0.0);
        let c0 = Camera::new(
            k,
            Pose::from_center(
                Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
                Vector3::new(-5.0, 0.0, -1.0),
            ),
        )
        .unwrap();
        let c1 = Camera::new(
            k,
            Pose::from_center(
                Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
                Vector3::new(0.0, -5.0, 1.0),
            ),
        )
        .unwrap();
        assert!((c0.direction_in_world(&Vector2::zeros()) - Vector3::x()).norm() < 1e-15);
        assert!((c1.direction_in_world(&Vector2::zeros()) - Vector3::y()).norm() < 1e-15);
        let views = [
            View::new(&c0, Vector2::zeros()),
            View::new(&c1, Vector2::zeros()),
        ];
        let estimate = Midpoint.triangulate(&views).unwrap();
        assert!(estimate.point.norm() < 1e-14, "{}", estimate.point);
    }

    #[test]
    fn parallel_rays_are_reported() {
        let c0 = camera_at(Vector3::new(-5.0, 0.0, 0.0));
        let c1 = camera_at(Vector3::new(-10.0, 0.0, 0.0));
        let centre = Vector2::new(320.0, 240.0);
        let views = [View::new(&c0, centre), View::new(&c1, centre)];
        assert_eq!(
            Midpoint.triangulate(&views),
            Err(TriangulationError::ParallelRays)
        );
    }
}
