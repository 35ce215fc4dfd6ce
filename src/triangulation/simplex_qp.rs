use nalgebra::{DMatrix, DVector};

/// Minimises `1/2 l^T Q l - r^T l` over the unit simplex (`l >= 0`, `sum l = 1`) by a
/// primal active-set method from the vertex `start`; `Q` symmetric positive semidefinite.
///
/// Each step solves the equality-constrained problem on the active set (a ridge of
/// `1e-13` times the mean diagonal keeps it regular when `Q` is rank-deficient); a
/// solution with a negative weight is cut back to the simplex boundary and the blocking
/// index dropped; otherwise the index of most negative reduced gradient joins. Stops when
/// no index improves, or after `4 m + 20` steps.
pub(crate) fn simplex_qp(q: &DMatrix<f64>, r: &[f64], start: usize) -> Vec<f64> {
    let m = r.len();
    let ridge = 1e-13 * (q.trace().abs() / m as f64).max(f64::MIN_POSITIVE);
    let scale = r.iter().fold(0.0f64, |a, &b| a.max(b.abs())) + q.trace().abs();
    let tolerance = 1e-15 * scale;
    let mut lambda = vec![0.0; m];
    let mut active = vec![false; m];
    lambda[start] = 1.0;
    active[start] = true;
    for _ in 0..4 * m + 20 {
        let indices: Vec<usize> = (0..m).filter(|&i| active[i]).collect();
        let k = indices.len();
        let mut kkt = DMatrix::zeros(k + 1, k + 1);
        let mut rhs = DVector::zeros(k + 1);
        for (a, &i) in indices.iter().enumerate() {
            for (b, &j) in indices.iter().enumerate() {
                kkt[(a, b)] = q[(i, j)];
            }
            kkt[(a, a)] += ridge;
            kkt[(a, k)] = 1.0;
            kkt[(k, a)] = 1.0;
            rhs[a] = r[i];
        }
        rhs[k] = 1.0;
        let Some(solution) = kkt.lu().solve(&rhs) else {
            break;
        };
        if (0..k).all(|a| solution[a] >= 0.0) {
            for (a, &i) in indices.iter().enumerate() {
                lambda[i] = solution[a];
            }
            let nu = solution[k];
            let entering = (0..m)
                .filter(|&j| !active[j])
                .map(|j| {
                    let reduced: f64 =
                        (0..m).map(|i| q[(j, i)] * lambda[i]).sum::<f64>() - r[j] + nu;
                    (j, reduced)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match entering {
                Some((j, reduced)) if reduced < -tolerance => active[j] = true,
                _ => break,
            }
        } else {
            let mut step = 1.0f64;
            for (a, &i) in indices.iter().enumerate() {
                if solution[a] < 0.0 {
                    step = step.min(lambda[i] / (lambda[i] - solution[a]));
                }
            }
            for (a, &i) in indices.iter().enumerate() {
                lambda[i] += step * (solution[a] - lambda[i]);
                if lambda[i] <= 1e-300 || (solution[a] < 0.0 && lambda[i] <= 1e-15) {
                    lambda[i] = 0.0;
                    active[i] = false;
                }
            }
            if !active.iter().any(|&a| a) {
                // Cannot happen on the simplex; restart from the vertex rather than loop.
                lambda = vec![0.0; m];
                lambda[start] = 1.0;
                active[start] = true;
                break;
            }
        }
    }
    let total: f64 = lambda.iter().sum();
    lambda.iter().map(|l| l / total).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_over_the_simplex_like_a_dense_grid() {
        // Q = g g^T for g = (1, -1, 2): min 1/2 (l1 - l2 + 2 l3)^2 - r.l over the simplex.
        let g = [1.0, -1.0, 2.0];
        let q = DMatrix::from_fn(3, 3, |i, j| g[i] * g[j]);
        let r = [0.3, 0.1, 0.2];
        let lambda = simplex_qp(&q, &r, 0);
        let objective = |l: &[f64]| {
            let gl: f64 = (0..3).map(|i| g[i] * l[i]).sum();
            0.5 * gl * gl - (0..3).map(|i| r[i] * l[i]).sum::<f64>()
        };
        let best = objective(&lambda);
        let n = 400;
        for i in 0..=n {
            for j in 0..=n - i {
                let l = [
                    f64::from(i) / f64::from(n),
                    f64::from(j) / f64::from(n),
                    f64::from(n - i - j) / f64::from(n),
                ];
                assert!(best <= objective(&l) + 1e-12, "{lambda:?} above {l:?}");
            }
        }
        assert!(lambda.iter().all(|&l| l >= 0.0));
        assert!((lambda.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }
}
