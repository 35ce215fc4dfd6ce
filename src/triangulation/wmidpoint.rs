use nalgebra::Vector3;

use super::two_view::{PARALLEL_SINE, check_baseline};
use super::{Estimate, Method, RelativeRays, TriangulationError, Triangulator, View};

/// Generalised weighted mid-point: the inverse-depth-weighted mean of two anchors placed on
/// the rays by the sine rule (two views).
///
/// # Method
/// In camera-1 coordinates ray 0 is `t + l0 m0`, ray 1 is `l1 m1` (unit `m0 = R01 f0`,
/// `m1 = f1`, `t = t01`). The sine rule in the triangle (centre 0, centre 1, point) gives
/// the depths `l0 = |m1 x t| / |m0 x m1|`, `l1 = |m0 x t| / |m0 x m1|`. Sign-flip test
/// (cheirality): the signs `(s0, s1)` kept are those of the four that bring the anchors
/// `t + s0 l0 m0` and `s1 l1 m1` closest together; `(+, +)` means in front of both cameras.
/// With `A0 = t + s0 l0 m0`, `A1 = s1 l1 m1` and weights `1/l0`, `1/l1`:
/// `X = (l1 A0 + l0 A1) / (l0 + l1)`, mapped back to the world by `R1^T (X - t1)`.
///
/// # Reference
/// S. H. Lee, J. Civera, "Triangulation: why optimize?", BMVC 2019, section 4 (the
/// generalised weighted mid-point) and its cheirality test.
///
/// # Degenerate cases
/// Coincident centres: [`TriangulationError::Degenerate`]. Parallel rays
/// (`|m0 x m1| <= PARALLEL_SINE`, e.g. a point at infinity): [`TriangulationError::ParallelRays`].
/// A point behind a camera (the sign-flip test picks a negative sign) is returned at its
/// signed depths, behind that camera, so the diagnostics flag it `behind_camera`; the paper
/// discards such points, we report them.
#[derive(Debug, Clone, Copy, Default)]
pub struct WeightedMidpoint;

impl Triangulator for WeightedMidpoint {
    fn method(&self) -> Method {
        Method::WeightedMidpoint
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let RelativeRays { t01: t, m0, m1 } = RelativeRays::new(views);
        check_baseline(&t, views)?;
        let point_in_cam1 = weighted_midpoint(&t, &m0, &m1)?;
        Ok(Estimate::converged(RelativeRays::to_world(
            views,
            &point_in_cam1,
        )))
    }
}

/// The weighted mid-point of unit rays `t + l0 m0` and `l1 m1`, in camera-1 coordinates.
pub(crate) fn weighted_midpoint(
    t: &Vector3<f64>,
    m0: &Vector3<f64>,
    m1: &Vector3<f64>,
) -> Result<Vector3<f64>, TriangulationError> {
    let cross = m0.cross(m1).norm();
    if !(cross > PARALLEL_SINE) {
        return Err(TriangulationError::ParallelRays);
    }
    let l0 = m1.cross(t).norm() / cross;
    let l1 = m0.cross(t).norm() / cross;
    let (a0, a1) = (m0 * l0, m1 * l1);
    // Sign-flip test: |t + s0 a0 - s1 a1|^2 over the four sign pairs; only the cross terms
    // change sign, so compare them.
    let (p, q, r) = (t.dot(&a0), t.dot(&a1), a0.dot(&a1));
    let gap = |s0: f64, s1: f64| s0 * p - s1 * q - s0 * s1 * r;
    let mut signs = (1.0, 1.0);
    for candidate in [(1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        if gap(candidate.0, candidate.1) < gap(signs.0, signs.1) {
            signs = candidate;
        }
    }
    let anchor0 = t + a0 * signs.0;
    let anchor1 = a1 * signs.1;
    Ok((anchor0 * l1 + anchor1 * l0) / (l0 + l1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_rays_give_their_intersection_in_front_and_behind() {
        let t = Vector3::new(1.0, 0.2, -0.1);
        for point in [Vector3::new(0.3, -0.2, 4.0), Vector3::new(0.3, -0.2, -4.0)] {
            let m0 = (point - t).normalize();
            let m1 = point.normalize();
            let x = weighted_midpoint(&t, &m0, &m1).unwrap();
            assert!((x - point).norm() < 1e-13, "{x} vs {point}");
        }
        // Behind camera 0 only: ray 0 points away from the point.
        let point = Vector3::new(0.3, -0.2, 4.0);
        let m0 = -(point - t).normalize();
        let x = weighted_midpoint(&t, &m0, &point.normalize()).unwrap();
        assert!((x - point).norm() < 1e-13, "{x}");
    }
}
