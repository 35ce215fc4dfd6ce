//! Robust two-view estimation: MSAC on the Sampson error in pixels with adaptive stopping
//! and local optimisation, or a fit to all correspondences without sampling.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::{
    Correspondences, EssentialSolver, RelativePose, SfmError, refine_essential,
    relative_pose::ray_depths, relative_pose_from_essential,
};

/// Sampling settings of RANSAC; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacOptions {
    /// Probability that at least one all-inlier sample was drawn before stopping. Default 0.999.
    pub confidence: f64,
    /// Hard cap on the samples drawn. Default 10000.
    pub max_iterations: usize,
    /// Samples drawn before adaptive stopping may end the loop. Default 10.
    pub min_iterations: usize,
    /// Refit every new best model on its inliers (and once more at the end). Default true.
    pub local_optimisation: bool,
}

impl Default for RansacOptions {
    fn default() -> Self {
        Self {
            confidence: 0.999,
            max_iterations: 10_000,
            min_iterations: 10,
            local_optimisation: true,
        }
    }
}

/// How a two-view essential matrix is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimationOptions {
    pub solver: EssentialSolver,
    /// Inlier threshold on the Sampson error, pixels; also the MSAC truncation. Default 2.
    pub threshold_px: f64,
    /// `Some`: RANSAC (MSAC scoring). `None`: fit all correspondences without sampling, as
    /// for outlier-free data. Default `None`.
    pub ransac: Option<RansacOptions>,
}

impl Default for EstimationOptions {
    fn default() -> Self {
        Self {
            solver: EssentialSolver::default(),
            threshold_px: 2.0,
            ransac: None,
        }
    }
}

impl EstimationOptions {
    /// Checks ranges: a positive finite threshold, a confidence in (0, 1), a non-zero cap.
    pub fn validate(&self) -> Result<(), SfmError> {
        if !(self.threshold_px.is_finite() && self.threshold_px > 0.0) {
            return Err(SfmError::InvalidOption {
                field: "threshold_px",
                reason: format!("must be a positive number, got {}", self.threshold_px),
            });
        }
        if let Some(ransac) = &self.ransac {
            if !(ransac.confidence > 0.0 && ransac.confidence < 1.0) {
                return Err(SfmError::InvalidOption {
                    field: "ransac.confidence",
                    reason: format!("must be in (0, 1), got {}", ransac.confidence),
                });
            }
            if ransac.max_iterations == 0 {
                return Err(SfmError::InvalidOption {
                    field: "ransac.max_iterations",
                    reason: "must be at least 1".to_owned(),
                });
            }
        }
        Ok(())
    }
}

/// The essential matrix of a camera pair, its pose and its inliers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwoViewEstimate {
    /// Unit-norm essential matrix, `x1^T E x0 = 0`.
    pub essential: Matrix3<f64>,
    pub pose: RelativePose,
    /// Per correspondence: Sampson error below the threshold and in front of both cameras.
    pub inliers: Vec<bool>,
    pub inlier_count: usize,
    /// MSAC cost `sum_i min(e_i, T)^2` (px^2), points behind a camera counted as `T^2`.
    pub cost: f64,
    /// Samples drawn (0 without RANSAC).
    pub iterations: usize,
}

/// Estimates the essential matrix and relative pose of a camera pair.
///
/// # Method
/// MSAC (Torr & Zisserman 2000): each minimal sample's solutions are scored by
/// `sum_i min(e_i^2, T^2)`, `e_i` the Sampson error in pixels; the loop stops once
/// `k >= log(1 - p) / log(1 - w^s)` samples were drawn (`w` the best inlier ratio, `s` the
/// sample size). Local optimisation (Chum, Matas, Kittler 2003, the simple inner refit):
/// every new best model is refitted by the non-minimal solver on its inliers while the cost
/// decreases; the final model is refitted once more, algebraically and by a non-linear
/// least-squares refinement of the Sampson errors of its inliers ([`refine_essential`]),
/// each kept only if its cost is lower. Among the solutions of a fit, the one
/// with the lowest cheirality-aware cost wins: a point behind either camera of the best
/// decomposition costs `T^2`, like an outlier. Without RANSAC the solver is run once on all
/// correspondences and the same rule picks the solution.
///
/// # Errors
/// Too few correspondences for the solver, invalid options, no solution at all.
pub fn estimate_two_view(
    correspondences: &Correspondences,
    options: &EstimationOptions,
    rng: &mut impl Rng,
) -> Result<TwoViewEstimate, SfmError> {
    options.validate()?;
    let solver = options.solver;
    let n = correspondences.len();
    if n < solver.sample_size() {
        return Err(SfmError::TooFewCorrespondences {
            solver: solver.name(),
            needed: solver.sample_size(),
            got: n,
        });
    }
    let threshold = options.threshold_px;
    let [x0, x1] = &correspondences.normalized;
    let (candidates, iterations) = match &options.ransac {
        None => (solver.solve(x0, x1)?, 0),
        Some(ransac) => {
            let (best, iterations) = msac(correspondences, solver, threshold, ransac, rng)?;
            let mut candidates = vec![best];
            if ransac.local_optimisation {
                let inliers = inlier_indices(correspondences, &best, threshold);
                candidates.extend(fit_subset(correspondences, solver, &inliers));
                candidates.extend(refine_essential(correspondences, &best, &inliers));
            }
            (candidates, iterations)
        }
    };
    let mut best: Option<TwoViewEstimate> = None;
    for essential in candidates {
        // The truncated Sampson cost bounds the cost below (each of its terms is at most the
        // scored one, and cheirality only turns inliers into outliers): a candidate that
        // cannot beat the best is not decomposed.
        if best
            .as_ref()
            .is_some_and(|b| msac_cost(correspondences, &essential, threshold) >= b.cost)
        {
            continue;
        }
        let Ok(estimate) = score_with_cheirality(correspondences, &essential, threshold) else {
            continue;
        };
        if best.as_ref().is_none_or(|b| estimate.cost < b.cost) {
            best = Some(TwoViewEstimate {
                iterations,
                ..estimate
            });
        }
    }
    best.ok_or(SfmError::NoEssentialMatrix {
        reason: "no solution puts a point in front of both cameras",
    })
}

/// The MSAC loop; returns the best model (after local optimisation) and the samples drawn.
fn msac(
    correspondences: &Correspondences,
    solver: EssentialSolver,
    threshold: f64,
    options: &RansacOptions,
    rng: &mut impl Rng,
) -> Result<(Matrix3<f64>, usize), SfmError> {
    let n = correspondences.len();
    let s = solver.sample_size();
    let [x0, x1] = &correspondences.normalized;
    let mut best: Option<(Matrix3<f64>, f64)> = None;
    let mut needed = options.max_iterations;
    let mut iterations = 0;
    let mut sample = Vec::with_capacity(s);
    let (mut s0, mut s1) = (Vec::with_capacity(s), Vec::with_capacity(s));
    while iterations < options.max_iterations
        && (iterations < needed || iterations < options.min_iterations)
    {
        iterations += 1;
        draw_sample(rng, n, s, &mut sample);
        s0.clear();
        s1.clear();
        s0.extend(sample.iter().map(|&i| x0[i]));
        s1.extend(sample.iter().map(|&i| x1[i]));
        let Ok(models) = solver.solve(&s0, &s1) else {
            continue;
        };
        for model in models {
            let cost = msac_cost(correspondences, &model, threshold);
            if best.is_some_and(|(_, c)| cost >= c) {
                continue;
            }
            let mut improved = (model, cost);
            if options.local_optimisation {
                improved = local_optimisation(correspondences, solver, threshold, improved);
            }
            best = Some(improved);
            let inliers = inlier_indices(correspondences, &improved.0, threshold).len();
            needed = needed.min(adaptive_iterations(inliers, n, s, options.confidence));
        }
    }
    best.map(|(model, _)| (model, iterations))
        .ok_or(SfmError::NoEssentialMatrix {
            reason: "no sample gave a solution",
        })
}

/// Samples needed for `confidence` with inlier ratio `inliers / n`:
/// `log(1 - p) / log(1 - w^s)`, capped at `usize::MAX`.
fn adaptive_iterations(inliers: usize, n: usize, s: usize, confidence: f64) -> usize {
    let w = inliers as f64 / n as f64;
    let all_inliers = w.powi(s as i32);
    if all_inliers >= 1.0 {
        return 0;
    }
    if all_inliers <= 0.0 {
        return usize::MAX;
    }
    let k = (1.0 - confidence).ln() / (1.0 - all_inliers).ln();
    if k.is_finite() {
        k.ceil().max(0.0) as usize
    } else {
        usize::MAX
    }
}

/// `s` distinct indices in `0..n`, uniformly (rejection of repeats; `s` is small).
fn draw_sample(rng: &mut impl Rng, n: usize, s: usize, sample: &mut Vec<usize>) {
    sample.clear();
    while sample.len() < s {
        let i = rng.random_range(0..n);
        if !sample.contains(&i) {
            sample.push(i);
        }
    }
}

/// Refits on the inliers while the MSAC cost decreases (at most 4 refits).
fn local_optimisation(
    correspondences: &Correspondences,
    solver: EssentialSolver,
    threshold: f64,
    mut best: (Matrix3<f64>, f64),
) -> (Matrix3<f64>, f64) {
    for _ in 0..4 {
        let inliers = inlier_indices(correspondences, &best.0, threshold);
        let refit = fit_subset(correspondences, solver, &inliers)
            .into_iter()
            .map(|model| (model, msac_cost(correspondences, &model, threshold)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match refit {
            Some(candidate) if candidate.1 < best.1 => best = candidate,
            _ => break,
        }
    }
    best
}

/// The solver's solutions on a subset (none when the subset is too small or degenerate).
fn fit_subset(
    correspondences: &Correspondences,
    solver: EssentialSolver,
    indices: &[usize],
) -> Vec<Matrix3<f64>> {
    if indices.len() < solver.sample_size() {
        return Vec::new();
    }
    let [x0, x1] = &correspondences.normalized;
    let s0: Vec<Vector3<f64>> = indices.iter().map(|&i| x0[i]).collect();
    let s1: Vec<Vector3<f64>> = indices.iter().map(|&i| x1[i]).collect();
    solver.solve(&s0, &s1).unwrap_or_default()
}

fn msac_cost(correspondences: &Correspondences, essential: &Matrix3<f64>, threshold: f64) -> f64 {
    let t2 = threshold * threshold;
    correspondences
        .sampson_errors_px(essential)
        .map(|e| (e * e).min(t2))
        .sum()
}

fn inlier_indices(
    correspondences: &Correspondences,
    essential: &Matrix3<f64>,
    threshold: f64,
) -> Vec<usize> {
    correspondences
        .sampson_errors_px(essential)
        .enumerate()
        .filter(|(_, e)| *e < threshold)
        .map(|(i, _)| i)
        .collect()
}

/// Pose by cheirality over all correspondences, and the cheirality-aware MSAC cost.
fn score_with_cheirality(
    correspondences: &Correspondences,
    essential: &Matrix3<f64>,
    threshold: f64,
) -> Result<TwoViewEstimate, SfmError> {
    let [x0, x1] = &correspondences.normalized;
    let pose = relative_pose_from_essential(essential, x0, x1)?;
    let t2 = threshold * threshold;
    let mut cost = 0.0;
    let inliers: Vec<bool> = correspondences
        .sampson_errors_px(essential)
        .zip(x0.iter().zip(x1))
        .map(|(e, (p, q))| {
            let in_front = ray_depths(&pose.rotation, &pose.translation, p, q)
                .is_some_and(|(l0, l1)| l0 > 0.0 && l1 > 0.0);
            let inlier = in_front && e < threshold;
            cost += if inlier { e * e } else { t2 };
            inlier
        })
        .collect();
    Ok(TwoViewEstimate {
        essential: *essential,
        pose,
        inlier_count: inliers.iter().filter(|i| **i).count(),
        inliers,
        cost,
        iterations: 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adaptive_stopping_follows_the_standard_formula() {
        // w = 0.5, s = 8, p = 0.99: log(0.01) / log(1 - 1/256) = 1176.6.
        assert_eq!(adaptive_iterations(50, 100, 8, 0.99), 1177);
        assert_eq!(adaptive_iterations(100, 100, 5, 0.99), 0);
        assert_eq!(adaptive_iterations(0, 100, 5, 0.99), usize::MAX);
    }
}
