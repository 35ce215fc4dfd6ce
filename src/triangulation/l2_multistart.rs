use nalgebra::Vector3;

use super::l2_n_view::{refine_l2, reprojection_cost};
use super::l2_two_view::triangulate_two_view_l2;
use super::{L2, TriangulationError, TriangulationOptions, Triangulator, View};

/// The N-view L2 point of [`L2`] set against Levenberg-Marquardt from every pair of views'
/// exact two-view optimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct L2MultiStart {
    /// [`L2`]'s point (Levenberg-Marquardt from the best linear start) and its cost
    /// (sum of squared pixel reprojection errors over every view).
    pub local: Vector3<f64>,
    pub local_cost: f64,
    /// The least-cost point over `local` and every pair's refined optimum.
    pub best: Vector3<f64>,
    pub best_cost: f64,
    /// Starts that gave a finite cost, `local` included.
    pub starts: usize,
}

/// Multi-start N-view L2: [`L2`]'s local minimum, then Levenberg-Marquardt over all views
/// from each pair's exact two-view optimum (Hartley-Sturm); the least cost wins.
///
/// # Method
/// For three or more views the L2 cost has no closed-form minimiser (Hartley & Zisserman,
/// 2nd ed., 12.5) and [`L2`] returns a local minimum. Each pair `(i, j)` of views has an
/// exact optimum; refined on every view it is another local minimum, and the least of
/// them bounds how often the single start misses the global one (a lower bound: the
/// global minimum may be none of them).
///
/// # Degenerate cases
/// A pair whose two-view optimum does not exist is skipped; the errors of [`L2`]'s own
/// start are returned as they are.
pub fn l2_multistart(
    views: &[View<'_>],
    options: &TriangulationOptions,
) -> Result<L2MultiStart, TriangulationError> {
    let local = L2 { options: *options }.estimate(views)?.point;
    let local_cost = reprojection_cost(views, &local);
    let (mut best, mut best_cost, mut starts) = (local, local_cost, 1);
    for i in 0..views.len() {
        for j in i + 1..views.len() {
            let Ok(start) = triangulate_two_view_l2(&[views[i], views[j]]) else {
                continue;
            };
            let point = refine_l2(views, start, options).point;
            let cost = reprojection_cost(views, &point);
            if cost.is_finite() {
                starts += 1;
                if cost < best_cost {
                    (best, best_cost) = (point, cost);
                }
            }
        }
    }
    Ok(L2MultiStart {
        local,
        local_cost,
        best,
        best_cost,
        starts,
    })
}
