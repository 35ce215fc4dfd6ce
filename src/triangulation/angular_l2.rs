use super::two_view::{check_baseline, point_from_coplanar_rays};
use super::{Estimate, Method, RelativeRays, TriangulationError, Triangulator, View};

/// Two-view triangulation minimising the sum of the squared sines of the angular errors.
///
/// # Method
/// For an epipolar plane of unit normal `n` (`n.t = 0`) the cost is
/// `(n.m0)^2 + (n.m1)^2 = n^T (m0 m0^T + m1 m1^T) n`: `n` is the smallest eigenvector of
/// that matrix restricted to the plane orthogonal to `t`. With `p_i` the projections of
/// `m_i` on that plane, the largest eigenvector `u` of `p0 p0^T + p1 p1^T` is `P v` where
/// `v` is the top eigenvector of the 2x2 Gram matrix `G = [[p0.p0, p0.p1], [p0.p1, p1.p1]]`
/// (closed form), and `n = t x u = t x (v0 m0 + v1 m1)`. Both rays are projected on the
/// plane, `mi' = mi - (mi.n) n / |n|^2`, and meet at the point (eq. 11), mapped to the
/// world by `R1^T (X - t1)`.
///
/// # Reference
/// S. H. Lee, J. Civera, "Closed-form optimal two-view triangulation based on angular
/// errors", ICCV 2019, section 4.2 (L2) and eq. (11).
///
/// # Degenerate cases
/// Coincident centres: [`TriangulationError::Degenerate`]; parallel corrected rays:
/// [`TriangulationError::ParallelRays`]. When `G` has a double eigenvalue every plane is
/// optimal and `v = (1, 0)` is used. A point behind a camera is returned (the diagnostics
/// flag it); the paper rejects it.
#[derive(Debug, Clone, Copy, Default)]
pub struct AngularL2;

impl Triangulator for AngularL2 {
    fn method(&self) -> Method {
        Method::AngularL2
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let RelativeRays { t01: t, m0, m1 } = RelativeRays::new(views);
        check_baseline(&t, views)?;
        let t2 = t.norm_squared();
        let (a0, a1) = (m0.dot(&t), m1.dot(&t));
        let g00 = 1.0 - a0 * a0 / t2;
        let g11 = 1.0 - a1 * a1 / t2;
        let g01 = m0.dot(&m1) - a0 * a1 / t2;
        let half = 0.5 * (g00 - g11);
        let top = 0.5 * (g00 + g11) + (half * half + g01 * g01).sqrt();
        let (va, vb) = ((g01, top - g00), (top - g11, g01));
        let na = va.0 * va.0 + va.1 * va.1;
        let nb = vb.0 * vb.0 + vb.1 * vb.1;
        let v = if na >= nb { va } else { vb };
        let v = if na.max(nb) > 0.0 { v } else { (1.0, 0.0) };
        let n = t.cross(&(m0 * v.0 + m1 * v.1));
        let n2 = n.norm_squared();
        if !(n2 > 0.0) {
            return Err(TriangulationError::ParallelRays);
        }
        let m0 = m0 - n * (m0.dot(&n) / n2);
        let m1 = m1 - n * (m1.dot(&n) / n2);
        let (point_in_cam1, _, _) = point_from_coplanar_rays(&t, &m0, &m1)?;
        Ok(Estimate::converged(RelativeRays::to_world(
            views,
            &point_in_cam1,
        )))
    }
}
