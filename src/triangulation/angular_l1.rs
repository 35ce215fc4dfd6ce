use super::two_view::{check_baseline, point_from_coplanar_rays};
use super::{Estimate, Method, RelativeRays, TriangulationError, Triangulator, View};

/// Two-view triangulation minimising the sum of the two angular errors (L1 angular).
///
/// # Method
/// Cost `theta0 + theta1`, the angles between the observed rays and the corrected rays,
/// which lie in one epipolar plane (normal `n`, `n.t = 0`). The minimum keeps one ray
/// unchanged: the one more perpendicular to the baseline. If `|m0 x t| >= |m1 x t|`,
/// `n = normalize(m0 x t)` and `m1' = m1 - (m1.n) n` (ray 0 kept); otherwise
/// `n = normalize(m1 x t)` and `m0' = m0 - (m0.n) n`. The point is where the corrected
/// rays meet (eq. 11), mapped to the world by `R1^T (X - t1)`.
///
/// # Reference
/// S. H. Lee, J. Civera, "Closed-form optimal two-view triangulation based on angular
/// errors", ICCV 2019, section 4.1 (L1) and eq. (11).
///
/// # Degenerate cases
/// Coincident centres: [`TriangulationError::Degenerate`]; parallel corrected rays (a
/// point at infinity, or both rays along the baseline): [`TriangulationError::ParallelRays`].
/// A point behind a camera is returned (the diagnostics flag it); the paper rejects it.
#[derive(Debug, Clone, Copy, Default)]
pub struct AngularL1;

impl Triangulator for AngularL1 {
    fn method(&self) -> Method {
        Method::AngularL1
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let RelativeRays { t01: t, m0, m1 } = RelativeRays::new(views);
        check_baseline(&t, views)?;
        let (n0, n1) = (m0.cross(&t), m1.cross(&t));
        let (m0, m1) = if n0.norm_squared() >= n1.norm_squared() {
            (m0, m1 - n0 * (m1.dot(&n0) / n0.norm_squared()))
        } else {
            (m0 - n1 * (m0.dot(&n1) / n1.norm_squared()), m1)
        };
        let (point_in_cam1, _, _) = point_from_coplanar_rays(&t, &m0, &m1)?;
        Ok(Estimate::converged(RelativeRays::to_world(
            views,
            &point_in_cam1,
        )))
    }
}
