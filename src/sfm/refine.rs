//! Non-linear refinement of an essential matrix on a set of correspondences.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::{Correspondences, relative_pose_from_essential};
use crate::geometry::rotation::{exp, skew};
use crate::geometry::sampson_residual;

/// Levenberg-Marquardt iterations of [`refine_essential`].
const ITERATIONS: usize = 10;

/// The essential matrix minimising the sum of squared Sampson errors (pixels) of the given
/// correspondences, from `essential`; `None` when fewer than 6 are given, no decomposition
/// has a point in front, or no step lowers the cost.
///
/// # Method
/// `E = [t]x R` with `(R, t)` the cheirality-chosen decomposition of `essential` on the
/// correspondences. Levenberg-Marquardt over the 5-dimensional manifold: `R <- exp(w) R`,
/// `t <- normalise(t + a b1 + b b2)` (`b1`, `b2` an orthonormal basis of `t`'s tangent
/// plane), with the signed Sampson residuals ([`sampson_residual`]) as residuals and their
/// Jacobian by forward differences; a step is kept only when it lowers the cost, and the
/// damping grows tenfold otherwise (up to 1e10, when the refinement ends). At most 10 steps.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 11.4.3 (Sampson error) and
/// appendix A6 (Levenberg-Marquardt); the local optimisation of LO-RANSAC with a non-linear
/// refit as in PoseLib and COLMAP.
pub fn refine_essential(
    correspondences: &Correspondences,
    essential: &Matrix3<f64>,
    indices: &[usize],
) -> Option<Matrix3<f64>> {
    if indices.len() < 6 {
        return None;
    }
    let [x0, x1] = &correspondences.normalized;
    let s0: Vec<Vector3<f64>> = indices.iter().map(|&i| x0[i]).collect();
    let s1: Vec<Vector3<f64>> = indices.iter().map(|&i| x1[i]).collect();
    let pose = relative_pose_from_essential(essential, &s0, &s1).ok()?;
    let pixels: Vec<(Vector2<f64>, Vector2<f64>)> = indices
        .iter()
        .map(|&i| (correspondences.pixels[0][i], correspondences.pixels[1][i]))
        .collect();
    let residuals = |rotation: &Matrix3<f64>, translation: &Vector3<f64>, out: &mut Vec<f64>| {
        let f = correspondences.fundamental(&(skew(translation) * rotation));
        out.clear();
        out.extend(pixels.iter().map(|(u0, u1)| sampson_residual(&f, *u0, *u1)));
    };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let (mut rotation, mut translation) = (pose.rotation, pose.translation);
    let mut current = Vec::with_capacity(pixels.len());
    let mut trial = Vec::with_capacity(pixels.len());
    residuals(&rotation, &translation, &mut current);
    let mut current_cost = cost(&current);
    if !current_cost.is_finite() {
        return None;
    }
    let start_cost = current_cost;
    let mut lambda = 1e-3;
    for _ in 0..ITERATIONS {
        let (b1, b2) = tangent_basis(&translation);
        let retract = |delta: &SVector<f64, 5>| {
            let r = exp(&Vector3::new(delta[0], delta[1], delta[2])) * rotation;
            let t = (translation + b1 * delta[3] + b2 * delta[4]).normalize();
            (r, t)
        };
        // Forward-difference Jacobian of the residuals in the 5 step coordinates.
        let h = 1e-7;
        let mut jtj = SMatrix::<f64, 5, 5>::zeros();
        let mut jtr = SVector::<f64, 5>::zeros();
        let mut columns = vec![vec![0.0; pixels.len()]; 5];
        for (k, column) in columns.iter_mut().enumerate() {
            let mut delta = SVector::<f64, 5>::zeros();
            delta[k] = h;
            let (r, t) = retract(&delta);
            residuals(&r, &t, &mut trial);
            for (c, (a, b)) in column.iter_mut().zip(trial.iter().zip(&current)) {
                *c = (a - b) / h;
            }
        }
        for i in 0..5 {
            jtr[i] = columns[i].iter().zip(&current).map(|(j, r)| j * r).sum();
            for k in 0..5 {
                jtj[(i, k)] = columns[i].iter().zip(&columns[k]).map(|(a, b)| a * b).sum();
            }
        }
        let improved = loop {
            let mut damped = jtj;
            for i in 0..5 {
                damped[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let step = damped.lu().solve(&(-jtr));
            if let Some(step) = step.filter(|s| s.iter().all(|v| v.is_finite())) {
                let (r, t) = retract(&step);
                residuals(&r, &t, &mut trial);
                let trial_cost = cost(&trial);
                if trial_cost < current_cost {
                    lambda = (lambda * 0.1).max(1e-12);
                    break Some((r, t, trial_cost));
                }
            }
            lambda *= 10.0;
            if lambda > 1e10 {
                break None;
            }
        };
        let Some((r, t, trial_cost)) = improved else {
            break;
        };
        let gain = current_cost - trial_cost;
        (rotation, translation, current_cost) = (r, t, trial_cost);
        std::mem::swap(&mut current, &mut trial);
        if gain <= 1e-12 * current_cost {
            break;
        }
    }
    (current_cost < start_cost).then(|| {
        let e = skew(&translation) * rotation;
        e / e.norm()
    })
}

/// An orthonormal basis of the plane perpendicular to the unit vector `t`.
fn tangent_basis(t: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if t.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b1 = t.cross(&helper).normalize();
    (b1, t.cross(&b1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Intrinsics, rotation};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn refinement_lowers_the_sampson_cost_and_keeps_exact_data_exact() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
        let r = rotation::exp(&Vector3::new(0.05, -0.2, 0.03));
        let t = Vector3::new(1.0, 0.1, 0.2).normalize();
        let (mut p0, mut p1, mut exact1) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..40 {
            let x = Vector3::new(
                rng.random::<f64>() * 4.0 - 2.0,
                rng.random::<f64>() * 4.0 - 2.0,
                6.0 + rng.random::<f64>() * 4.0,
            );
            let y = r * x + t;
            let project = |v: Vector3<f64>| k.project(&v);
            let noise = Vector2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
            p0.push(project(x));
            exact1.push(project(y));
            p1.push(project(y) + noise * 2.0);
        }
        let indices: Vec<usize> = (0..40).collect();
        let noisy = Correspondences::new([k, k], p0.clone(), p1).unwrap();
        // Start from a perturbed truth: the refinement must lower the cost and move back
        // towards the truth.
        let start = skew(&t) * rotation::exp(&Vector3::new(0.01, 0.0, -0.01)) * r;
        let refined = refine_essential(&noisy, &start, &indices).unwrap();
        let sum = |e: &Matrix3<f64>| noisy.sampson_errors_px(e).map(|v| v * v).sum::<f64>();
        assert!(sum(&refined) < sum(&start));
        assert!(sum(&refined) <= sum(&(skew(&t) * r)) * (1.0 + 1e-9));
        // Exact data: the truth is the minimum (zero cost); refinement from the truth stays
        // there (up to rounding) and from the perturbed start returns to it.
        let exact = Correspondences::new([k, k], p0, exact1).unwrap();
        let truth = skew(&t) * r / (skew(&t) * r).norm();
        let distance = |e: &Matrix3<f64>| (e - truth).norm().min((e + truth).norm());
        let from_truth = refine_essential(&exact, &(skew(&t) * r), &indices).unwrap_or(truth);
        assert!(distance(&from_truth) < 1e-9, "{}", distance(&from_truth));
        let from_start = refine_essential(&exact, &start, &indices).unwrap();
        assert!(distance(&from_start) < 1e-6, "{}", distance(&from_start));
    }
}
