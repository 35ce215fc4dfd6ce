use super::l2_n_view::{refine_l2, reprojection_cost};
use super::l2_two_view::triangulate_two_view_l2;
use super::{
    Certificate, Dlt, Estimate, Method, Midpoint, Optimality, TriangulationError,
    TriangulationOptions, Triangulator, View,
};

/// Optimal L2 triangulation: the least sum of squared pixel reprojection errors.
///
/// # Method
/// Two views: the exact global minimum by Hartley-Sturm (every real root of the degree-6
/// polynomial and `t = infinity`) (`l2_two_view.rs`). More views: Levenberg-Marquardt
/// on the reprojection error (`l2_n_view.rs`) from the linear estimate (midpoint or
/// DLT) with the lowest reprojection cost; the result is a local optimum, never costlier than its start,
/// with `converged` false when `options.max_iterations` was reached.
///
/// The point's [`Optimality`]: `exact` for two views, `not_certified` for more (a local
/// minimum; `l2_multistart` compares it with every pair's refined optimum), with the cost
/// in squared pixels.
///
/// # Reference
/// Hartley & Sturm, "Triangulation", CVIU 68(2) 1997; Hartley & Zisserman, Multiple View
/// Geometry, 2nd ed., 12.5 and A6.2.
///
/// # Degenerate cases
/// Two views: coincident centres or an observation at its epipole give
/// [`TriangulationError::Degenerate`], parallel corrected rays
/// [`TriangulationError::ParallelRays`]. More views: the errors of the linear start.
#[derive(Debug, Clone, Copy, Default)]
pub struct L2 {
    pub options: TriangulationOptions,
}

impl Triangulator for L2 {
    fn method(&self) -> Method {
        Method::L2
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        if views.len() == 2 {
            let point = triangulate_two_view_l2(views)?;
            let cost = reprojection_cost(views, &point);
            return Ok(Estimate::converged(point)
                .with_optimality(Optimality::new(Certificate::Exact, cost)));
        }
        let start = best_linear_start(views)?;
        let estimate = refine_l2(views, start, &self.options);
        let cost = reprojection_cost(views, &estimate.point);
        Ok(estimate.with_optimality(Optimality::new(Certificate::NotCertified, cost)))
    }
}

/// The linear estimate with the least reprojection cost.
fn best_linear_start(views: &[View<'_>]) -> Result<nalgebra::Vector3<f64>, TriangulationError> {
    let candidates = [Midpoint.estimate(views), Dlt.estimate(views)];
    let mut best: Option<(f64, nalgebra::Vector3<f64>)> = None;
    let mut first_error = None;
    for candidate in candidates {
        match candidate {
            Ok(estimate) => {
                let cost = reprojection_cost(views, &estimate.point);
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, estimate.point));
                }
            }
            Err(error) => {
                first_error.get_or_insert(error);
            }
        }
    }
    match (best, first_error) {
        (Some((_, point)), _) => Ok(point),
        (None, Some(error)) => Err(error),
        (None, None) => Err(TriangulationError::Degenerate {
            reason: "no linear start",
        }),
    }
}
