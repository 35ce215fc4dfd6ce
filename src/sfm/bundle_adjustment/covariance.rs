//! First-order marginal covariances of the adjusted points.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

use super::levenberg_marquardt::Solver;
use super::{Adjustment, BundleAdjustmentError, BundleAdjustmentOptions, BundleAdjustmentProblem};

/// Each adjusted point's 3x3 covariance (world units squared) and the pixel noise it
/// assumes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointCovariances {
    /// One per point, in the problem's order.
    pub covariances: Vec<Matrix3<f64>>,
    /// The standard deviation of each pixel coordinate the covariances are scaled by:
    /// the given one, or `sqrt(F / (m - n))` estimated from the final cost `F` with `m`
    /// residuals (two per observation) and `n` free parameters.
    pub pixel_sigma_px: f64,
}

/// The first-order marginal covariance of every point of `adjustment` (the result of
/// [`super::adjust`] on `problem` with `options`), for independent pixel errors of standard
/// deviation `pixel_sigma_px` per coordinate (estimated from the residuals when `None`).
///
/// # Method
/// At the adjusted estimate, the Gauss-Newton information `H = J^T W J` (the loss weights
/// `W` of `options`; all 1 without a robust loss) is split into the camera block `U`, the
/// point blocks `V_p` and the coupling `W_p`; with the Schur complement
/// `S = U - sum_p W_p V_p^-1 W_p^T`, point `p`'s block of `H^-1` is
/// `V_p^-1 + V_p^-1 W_p^T S^-1 W_p V_p^-1`, scaled by `sigma^2`.
///
/// # Gauge
/// The covariances are those of the points with camera 0's pose and the distance between
/// the centres of cameras 0 and 1 held fixed (the adjustment's gauge): the spread of the
/// points relative to camera 0, in a frame whose scale is that distance. Without a robust
/// loss this is the Cramer-Rao bound of that parametrisation; with one, `W` makes it the
/// covariance of the reweighted problem at its solution.
///
/// # Errors
/// Those of the problem's validation; a singular information (a point or the cameras not
/// determined by the observations); `pixel_sigma_px` not a positive number, or too few
/// residuals to estimate it.
pub fn point_covariances(
    problem: &BundleAdjustmentProblem,
    adjustment: &Adjustment,
    options: &BundleAdjustmentOptions,
    pixel_sigma_px: Option<f64>,
) -> Result<PointCovariances, BundleAdjustmentError> {
    let adjusted = BundleAdjustmentProblem {
        cameras: adjustment.cameras.clone(),
        points_in_world: adjustment.points_in_world.clone(),
        observations: problem.observations.clone(),
    };
    let (solver, cameras) = Solver::new(&adjusted, options)?;
    let points = &adjusted.points_in_world;
    let n = solver.camera_parameters();
    let residuals = 2 * adjusted.observations.len();
    let parameters = n + 3 * points.len();
    let variance = match pixel_sigma_px {
        Some(sigma) if sigma.is_finite() && sigma > 0.0 => sigma * sigma,
        Some(_) => {
            return Err(BundleAdjustmentError::InvalidOption {
                field: "pixel_sigma_px",
                reason: "must be a positive number of pixels",
            });
        }
        None if residuals > parameters => {
            adjustment.report.final_cost / (residuals - parameters) as f64
        }
        None => {
            return Err(BundleAdjustmentError::TooFewResiduals {
                residuals,
                parameters,
            });
        }
    };
    let (_, model) = solver.linearize(&cameras, points)?;
    let reduced = solver
        .reduce(&model, 0.0)
        .ok_or(BundleAdjustmentError::SingularInformation)?;
    let s_inverse = if n == 0 {
        DMatrix::zeros(0, 0)
    } else {
        reduced
            .s
            .cholesky()
            .ok_or(BundleAdjustmentError::SingularInformation)?
            .inverse()
    };
    let observations = &adjusted.observations;
    let mut covariances = Vec::with_capacity(points.len());
    for (p, v_inverse) in reduced.inverses.iter().enumerate() {
        // T_p = W_p V_p^-1, n x 3, non-zero in the rows of the cameras that see p.
        let mut rows: Vec<(usize, [f64; 3])> = Vec::new();
        for (position, a) in solver.track(p) {
            let (offset, count) = solver.layout(observations[a].camera);
            let t = model.w[position] * v_inverse;
            for r in 0..count {
                rows.push((offset + r, [t[(r, 0)], t[(r, 1)], t[(r, 2)]]));
            }
        }
        let mut coupled = Matrix3::zeros();
        for &(i, ti) in &rows {
            for &(j, tj) in &rows {
                let sij = s_inverse[(i, j)];
                for a in 0..3 {
                    for b in 0..3 {
                        coupled[(a, b)] += ti[a] * sij * tj[b];
                    }
                }
            }
        }
        let covariance = (v_inverse + coupled) * variance;
        if !covariance.iter().all(|x| x.is_finite()) {
            return Err(BundleAdjustmentError::SingularInformation);
        }
        covariances.push(covariance);
    }
    Ok(PointCovariances {
        covariances,
        pixel_sigma_px: variance.sqrt(),
    })
}
