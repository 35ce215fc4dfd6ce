use super::linf::minimax_estimate;
use super::ratio_cone::RatioCone;
use super::two_view::{check_baseline, point_from_coplanar_rays};
use super::{Estimate, L2, Method, RelativeRays, TriangulationError, Triangulator, View};

/// Triangulation minimising the largest angular error (L-infinity): closed form for two
/// views, the global minimum in front of every camera for more.
///
/// # Method
/// More than two views: the tangent of each angular error is a ratio
/// `|N X + n| / (m . X_cam)` as in `linf` (pseudoconvex in front of the camera), minimised
/// from the L2 point by the same local search with its optimality test and bisection
/// fallback; the [`super::Optimality`] cost is in degrees.
///
/// Two views:
/// The minimax epipolar plane makes equal angles with both unit rays: its normal is
/// `n = (m0 + m1) x t` or `n = (m0 - m1) x t` (both give `|n.m0| = |n.m1|`), the one of
/// larger norm (smaller common angle `asin(|det(m0, t, m1)| / |n|)`). Both rays are
/// projected onto the plane, `mi' = mi - (mi.n) n / |n|^2`, and meet at the point (eq. 11),
/// mapped to the world by `R1^T (X - t1)`.
///
/// # Reference
/// S. H. Lee, J. Civera, "Closed-form optimal two-view triangulation based on angular
/// errors", ICCV 2019, section 4.3 (L-infinity) and eq. (11).
///
/// # Degenerate cases
/// Coincident centres: [`TriangulationError::Degenerate`]; parallel corrected rays:
/// [`TriangulationError::ParallelRays`]. A point behind a camera is returned (the
/// diagnostics flag it); the paper rejects it.
#[derive(Debug, Clone, Copy, Default)]
pub struct AngularLinf;

impl Triangulator for AngularLinf {
    fn method(&self) -> Method {
        Method::AngularLinf
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        if views.len() > 2 {
            let start = L2::default().estimate(views)?.point;
            return Ok(minimax_estimate(views, start, RatioCone::angular, |t| {
                t.atan().to_degrees()
            }));
        }
        let RelativeRays { t01: t, m0, m1 } = RelativeRays::new(views);
        check_baseline(&t, views)?;
        let (plus, minus) = ((m0 + m1).cross(&t), (m0 - m1).cross(&t));
        let n = if plus.norm_squared() >= minus.norm_squared() {
            plus
        } else {
            minus
        };
        let n2 = n.norm_squared();
        let m0 = m0 - n * (m0.dot(&n) / n2);
        let m1 = m1 - n * (m1.dot(&n) / n2);
        let (point_in_cam1, _, _) = point_from_coplanar_rays(&t, &m0, &m1)?;
        Ok(Estimate::converged(RelativeRays::to_world(
            views,
            &point_in_cam1,
        )))
    }
}
