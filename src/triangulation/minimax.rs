use nalgebra::{DMatrix, Matrix3, Matrix3xX, SymmetricEigen, Vector3};

use super::ratio_cone::{RatioCone, SecondOrder, max_ratio};
use super::simplex_qp::simplex_qp;

/// A local minimiser of the largest ratio and whether its optimality test passed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalMinimax {
    pub y: Vector3<f64>,
    pub value: f64,
    /// The KKT test passed: the weights on the views at the maximum (within `1e-10`
    /// relative) sum to one and their weighted gradients cancel to `1e-8` of their
    /// weighted norms, or the value is below `1e-9` (a global minimum to that, every
    /// ratio being non-negative).
    pub certified: bool,
}

/// Below this the largest ratio is taken as the global minimum (the ratios are >= 0).
pub(crate) const NEGLIGIBLE: f64 = 1e-9;

/// Minimises `max_i r_i(Y)` from `start` (which must be in front of every camera) by
/// sequential quadratic programming on the epigraph, then tests the KKT conditions.
///
/// Each step minimises `max_i (r_i + g_i . d) + 1/2 d^T H d` (its dual, a QP over the
/// simplex of view weights `l`, solved by [`simplex_qp`]), `H` the Hessian of
/// `sum l_i r_i` for the previous weights with its eigenvalues floored at `1e-6` of the
/// largest (a positive-definite model). A backtracking line search on the largest ratio
/// (Armijo, `1e-4` of the model's decrease) keeps every iterate in front of the cameras.
/// Stops when the model's decrease is below `1e-15` of the value or the step fails.
///
/// A point that passes the test is a global minimum in front of the cameras: each ratio
/// is pseudoconvex there (Olsson, Eriksson & Kahl, ICCV 2007), so a point `Y'` with a
/// lower maximum would make every active gradient, and so their weighted sum, strictly
/// descend along `Y' - Y`, contradicting the sum being zero.
pub(crate) fn local_minimax(cones: &[RatioCone], start: Vector3<f64>) -> Option<LocalMinimax> {
    let mut y = start;
    let mut value = max_ratio(cones, &y);
    if !value.is_finite() {
        return None;
    }
    let m = cones.len();
    let mut lambda: Vec<f64> = vec![0.0; m];
    let mut kkt = None;
    for _ in 0..100 {
        let orders: Option<Vec<SecondOrder>> = cones.iter().map(|c| c.second_order(&y)).collect();
        let orders = orders?;
        value = orders.iter().fold(0.0, |a, o| a.max(o.value));
        if value <= NEGLIGIBLE {
            return Some(LocalMinimax {
                y,
                value,
                certified: true,
            });
        }
        let top = (0..m)
            .max_by(|&a, &b| orders[a].value.total_cmp(&orders[b].value))
            .unwrap_or(0);
        if lambda.iter().all(|&l| l == 0.0) {
            lambda[top] = 1.0;
        }
        let model = positive_definite_inverse(
            &orders
                .iter()
                .zip(&lambda)
                .fold(Matrix3::zeros(), |h, (o, &l)| h + o.hessian * l),
            &orders,
        );
        let gradients =
            Matrix3xX::from_columns(&orders.iter().map(|o| o.gradient).collect::<Vec<_>>());
        let scaled = model * &gradients;
        let q: DMatrix<f64> =
            DMatrix::from_fn(m, m, |i, j| gradients.column(i).dot(&scaled.column(j)));
        let values: Vec<f64> = orders.iter().map(|o| o.value).collect();
        lambda = simplex_qp(&q, &values, top);
        let combined = &gradients * nalgebra::DVector::from_column_slice(&lambda);
        let step = -(model * combined);
        kkt = Some(kkt_holds(&orders, &lambda, &combined, value));
        let linear_max = orders
            .iter()
            .map(|o| o.value + o.gradient.dot(&step))
            .fold(f64::NEG_INFINITY, f64::max);
        let decrease = value - linear_max;
        if !(decrease > 1e-15 * value) {
            break;
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial = y + step * alpha;
            let trial_value = max_ratio(cones, &trial);
            if trial_value <= value - 1e-4 * alpha * decrease {
                y = trial;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        kkt = None;
        if !accepted {
            break;
        }
    }
    let value = max_ratio(cones, &y);
    let certified = match kkt {
        Some(holds) => holds,
        None => final_kkt(cones, &y, &lambda, value),
    };
    let local = LocalMinimax {
        y,
        value,
        certified,
    };
    if certified {
        return Some(local);
    }
    Some(polish(cones, &local, &lambda).unwrap_or(local))
}

/// Newton's method on the KKT equations of the views with positive weight `S`:
/// `r_i(Y) = t` for `i` in `S`, `sum l_i g_i(Y) = 0`, `sum l_i = 1` (unknowns `Y`, `l_S`,
/// `t`; at most 8 steps). The polished point replaces the local one when its largest
/// ratio is no higher and it passes the KKT test with its own weights, every weight
/// non-negative.
fn polish(cones: &[RatioCone], local: &LocalMinimax, lambda: &[f64]) -> Option<LocalMinimax> {
    let active: Vec<usize> = (0..cones.len()).filter(|&i| lambda[i] > 1e-12).collect();
    let k = active.len();
    let mut y = local.y;
    let mut weights: Vec<f64> = active.iter().map(|&i| lambda[i]).collect();
    let mut level = local.value;
    for _ in 0..8 {
        let orders: Vec<SecondOrder> = active
            .iter()
            .map(|&i| cones[i].second_order(&y))
            .collect::<Option<_>>()?;
        let size = k + 4;
        let mut jacobian = DMatrix::zeros(size, size);
        let mut residual = nalgebra::DVector::zeros(size);
        for (a, (o, &l)) in orders.iter().zip(&weights).enumerate() {
            for r in 0..3 {
                for c in 0..3 {
                    jacobian[(r, c)] += l * o.hessian[(r, c)];
                }
                jacobian[(r, 3 + a)] = o.gradient[r];
                jacobian[(3 + k, 3 + a)] = 1.0;
                jacobian[(3 + a, r)] = o.gradient[r];
                residual[r] += l * o.gradient[r];
            }
            jacobian[(3 + a, 3 + k)] = -1.0;
            residual[3 + a] = o.value - level;
        }
        residual[3 + k] = weights.iter().sum::<f64>() - 1.0;
        let delta = jacobian.lu().solve(&(-residual))?;
        y += Vector3::new(delta[0], delta[1], delta[2]);
        for a in 0..k {
            weights[a] += delta[3 + a];
        }
        level += delta[3 + k];
        if Vector3::new(delta[0], delta[1], delta[2]).norm() <= 1e-15 * (1.0 + y.norm()) {
            break;
        }
    }
    let value = max_ratio(cones, &y);
    if !(value <= local.value) || weights.iter().any(|&l| l < 0.0) {
        return None;
    }
    let mut full = vec![0.0; cones.len()];
    for (a, &i) in active.iter().enumerate() {
        full[i] = weights[a];
    }
    final_kkt(cones, &y, &full, value).then_some(LocalMinimax {
        y,
        value,
        certified: true,
    })
}

/// The KKT test at `y` with weights `lambda` (see [`LocalMinimax::certified`]).
fn kkt_holds(orders: &[SecondOrder], lambda: &[f64], combined: &Vector3<f64>, value: f64) -> bool {
    let mut weighted_norm = 0.0;
    let mut slack = 0.0;
    for (o, &l) in orders.iter().zip(lambda) {
        weighted_norm += l * o.gradient.norm();
        slack += l * (value - o.value);
    }
    combined.norm() <= 1e-8 * weighted_norm && slack <= 1e-10 * value
}

fn final_kkt(cones: &[RatioCone], y: &Vector3<f64>, lambda: &[f64], value: f64) -> bool {
    let Some(orders) = cones
        .iter()
        .map(|c| c.second_order(y))
        .collect::<Option<Vec<_>>>()
    else {
        return false;
    };
    let combined = orders
        .iter()
        .zip(lambda)
        .fold(Vector3::zeros(), |s, (o, &l)| s + o.gradient * l);
    kkt_holds(&orders, lambda, &combined, value)
}

/// The inverse of the Hessian with its eigenvalues floored at `1e-6` of the largest
/// magnitude (or, for a zero Hessian, at the gradients' squared norm over the value).
fn positive_definite_inverse(hessian: &Matrix3<f64>, orders: &[SecondOrder]) -> Matrix3<f64> {
    let eigen = SymmetricEigen::new(*hessian);
    let largest = eigen
        .eigenvalues
        .iter()
        .fold(0.0f64, |a, &b| a.max(b.abs()));
    let fallback = orders
        .iter()
        .map(|o| o.gradient.norm_squared() / o.value.max(f64::MIN_POSITIVE))
        .fold(0.0f64, f64::max);
    let floor = (1e-6 * largest)
        .max(1e-12 * fallback)
        .max(f64::MIN_POSITIVE);
    let inverse = eigen.eigenvalues.map(|e| 1.0 / e.max(floor));
    eigen.eigenvectors * Matrix3::from_diagonal(&inverse) * eigen.eigenvectors.transpose()
}
