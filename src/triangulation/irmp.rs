use nalgebra::{Matrix3, Vector3};

use super::centres::check_distinct_centres;
use super::midpoint::solve_normal_equations;
use super::{Estimate, Method, TriangulationError, TriangulationOptions, Triangulator, View};

/// Iteratively reweighted mid-point (IRMP): the mid-point re-solved with weights
/// `1 / |X - c_i|^2` until it stops moving.
///
/// # Method
/// The mid-point minimises `sum_i |A_i (X - c_i)|^2` (`A_i = I - d_i d_i^T`, unit `d_i`),
/// the squared distances to the rays; `|A_i (X - c_i)| = |X - c_i| sin(theta_i)` with
/// `theta_i` the angle at `c_i` between the ray and the point. Weighting each term by
/// `w_i = 1 / |X - c_i|^2`, evaluated at the previous estimate, turns the cost into
/// `sum_i sin^2(theta_i)`. Start: the unweighted mid-point `X_0`; step `k`:
/// `(sum w_i A_i) X_{k+1} = sum w_i A_i c_i`, `w_i = 1 / |X_k - c_i|^2`. Stop when
/// `|X_{k+1} - X_k| <= tolerance * min_i |X_{k+1} - c_i|` (a step small relative to the
/// nearest camera, so the rule is invariant to the world's scale); after
/// `max_iterations` steps the last iterate is returned with `converged = false`.
/// The weights are scaled so that their largest is 1 (the solution does not change).
///
/// # Reference
/// K. Yang, W. Fang, Y. Zhao, N. Deng, "Iteratively reweighted midpoint method for fast
/// multiple view triangulation", IEEE RA-L 4(2), 708-715, 2019 (weighting and stopping
/// rule as summarised in docs/triangulation.md).
///
/// # Degenerate cases
/// As the mid-point: every centre coincident gives [`TriangulationError::Degenerate`],
/// parallel rays [`TriangulationError::ParallelRays`]. An iterate at a camera centre (zero
/// distance, infinite weight) gives [`TriangulationError::Degenerate`]. Points behind a
/// camera are returned (the weights use distances, not depths); diagnostics flag them.
#[derive(Debug, Clone, Copy)]
pub struct Irmp {
    pub max_iterations: usize,
    pub tolerance: f64,
}

impl Default for Irmp {
    fn default() -> Self {
        Self::new(&TriangulationOptions::default())
    }
}

impl Irmp {
    pub fn new(options: &TriangulationOptions) -> Self {
        Self {
            max_iterations: options.max_iterations,
            tolerance: options.tolerance,
        }
    }

    /// One reweighting step from `point`: the weighted mid-point with `w_i = 1/|point - c_i|^2`.
    ///
    /// # Errors
    /// `point` at a camera centre, or (numerically) parallel rays.
    pub fn step(
        views: &[View<'_>],
        point: &Vector3<f64>,
    ) -> Result<Vector3<f64>, TriangulationError> {
        let nearest = views
            .iter()
            .map(|v| (point - v.camera.center()).norm_squared())
            .fold(f64::INFINITY, f64::min);
        if !(nearest > 0.0) {
            return Err(TriangulationError::Degenerate {
                reason: "the estimate reached a camera centre",
            });
        }
        weighted_midpoint(views, |c| nearest / (point - c).norm_squared())
    }
}

/// `(sum w_i A_i) X = sum w_i A_i c_i` with `w_i = weight(c_i)`.
fn weighted_midpoint(
    views: &[View<'_>],
    weight: impl Fn(&Vector3<f64>) -> f64,
) -> Result<Vector3<f64>, TriangulationError> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for view in views {
        let d = view.camera.direction_in_world(&view.pixel);
        let c = view.camera.center();
        let a_i = (Matrix3::identity() - d * d.transpose()) * weight(c);
        b += a_i * c;
        a += a_i;
    }
    solve_normal_equations(&a, &b)
}

impl Triangulator for Irmp {
    fn method(&self) -> Method {
        Method::Irmp
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        check_distinct_centres(views)?;
        let mut point = weighted_midpoint(views, |_| 1.0)?;
        for _ in 0..self.max_iterations {
            let next = Self::step(views, &point)?;
            let step = (next - point).norm();
            point = next;
            let nearest = views
                .iter()
                .map(|v| (point - v.camera.center()).norm())
                .fold(f64::INFINITY, f64::min);
            if step <= self.tolerance * nearest {
                return Ok(Estimate::converged(point));
            }
        }
        Ok(Estimate {
            point,
            converged: false,
            optimality: None,
        })
    }
}
