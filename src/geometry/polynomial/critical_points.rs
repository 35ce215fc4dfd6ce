//! Root isolation by critical points: the method [`super::real_roots`] falls back on
//! (degrees 1 and 2, and wherever the Sturm sequence cannot be trusted).

use super::arithmetic::evaluate_with_magnitude;
use super::newton::{bracketed_newton, midpoint};
use super::roots::{MAX_DEGREE, Roots};

/// The distinct roots in the finite `[lo, hi]` of `p` (degree `n >= 1`, `p[n] != 0`) by
/// critical-point isolation (see [`real_roots`]).
pub(super) fn critical_point_roots(p: &[f64], lo: f64, hi: f64) -> Roots {
    let degree = p.len() - 1;
    let mut roots = Roots::empty();
    // derivatives[k] holds the coefficients of p^(k), of degree `degree - k`.
    let mut derivatives = [[0.0; MAX_DEGREE + 1]; MAX_DEGREE];
    derivatives[0][..=degree].copy_from_slice(p);
    for k in 1..degree {
        for i in 0..=degree - k {
            derivatives[k][i] = (i + 1) as f64 * derivatives[k - 1][i + 1];
        }
    }

    // Roots of the linear p^(n-1), then each level's roots bracket the next level's.
    let linear = &derivatives[degree - 1];
    let root = -linear[0] / linear[1];
    if (lo..=hi).contains(&root) {
        roots.push(root);
    }
    for k in (0..degree - 1).rev() {
        let critical = roots;
        roots = Roots::empty();
        roots_between_critical_points(
            &derivatives[k][..=degree - k],
            &derivatives[k + 1][..degree - k],
            &critical,
            lo,
            hi,
            &mut roots,
        );
    }
    roots
}

/// Roots of `p` in `[lo, hi]`, given the sorted roots `critical` of `dp = p'` in that
/// interval: `p` is monotone between consecutive critical points.
fn roots_between_critical_points(
    p: &[f64],
    dp: &[f64],
    critical: &[f64],
    lo: f64,
    hi: f64,
    roots: &mut Roots,
) {
    let tolerance_factor = (p.len() - 1) as f64 * f64::EPSILON;
    // Value at a piece's end, with values within rounding of zero snapped to zero.
    let snapped = |x: f64| {
        let (value, magnitude) = evaluate_with_magnitude(p, x);
        if magnitude.is_finite() && value.abs() <= tolerance_factor * magnitude {
            0.0
        } else {
            value
        }
    };
    let mut a = lo;
    let mut fa = snapped(a);
    if fa == 0.0 {
        roots.push(a);
    }
    for i in 0..=critical.len() {
        let b = if i < critical.len() { critical[i] } else { hi };
        if !(b > a) {
            continue;
        }
        let fb = snapped(b);
        if fb == 0.0 {
            roots.push(b);
        } else if fa != 0.0 && (fa < 0.0) != (fb < 0.0) {
            roots.push(bracketed_newton(p, dp, a, b, fa, midpoint(a, b)));
        }
        a = b;
        fa = fb;
    }
}
