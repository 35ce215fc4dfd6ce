use serde::{Deserialize, Serialize};

/// Tuning shared by the methods; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriangulationOptions {
    /// Iteration cap of the iterative methods (irmp, N-view l2). Default 50.
    pub max_iterations: usize,
    /// Relative step size below which an iterative method has converged. Default 1e-12.
    pub tolerance: f64,
    /// A point whose largest ray-pair angle is below this is flagged `low_parallax`
    /// (its position is still reported). Default 0.01 degrees.
    pub min_parallax_deg: f64,
    /// Attach a first-order 3x3 point covariance to each result (from the views'
    /// uncertainties; see `point_covariance`). Default false.
    pub covariance: bool,
}

impl Default for TriangulationOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-12,
            min_parallax_deg: 0.01,
            covariance: false,
        }
    }
}
