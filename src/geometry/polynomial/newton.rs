//! The bracketed Newton iteration both isolation methods refine a root with, and the
//! bracket split that shrinks any bracket to adjacent doubles.

use super::arithmetic::evaluate_with_derivative;

/// The root of `p` in `(a, b)`, where `p` is monotone and `p(a)`, `p(b)` have opposite
/// signs (`fa = p(a)`), from `start` inside the bracket: Newton steps kept inside the
/// shrinking bracket, and a bisection whenever Newton would leave the bracket or its step
/// is not at most half the step before last (Newton from far away is only linearly
/// convergent), as in Numerical Recipes' `rtsafe`. Converged when the Newton step is within
/// two ulps of the iterate. Every second bisection splits at [`midpoint`] (which halves
/// the bracket in bit-pattern space, so that any bracket shrinks to adjacent doubles within
/// the 200 iterations), the others at the arithmetic midpoint (the faster cut of an
/// ordinary bracket such as `[0, b]`).
pub(super) fn bracketed_newton(
    p: &[f64],
    dp: &[f64],
    mut a: f64,
    mut b: f64,
    fa: f64,
    start: f64,
) -> f64 {
    let a_negative = fa < 0.0;
    let mut x = start;
    let mut step = f64::INFINITY;
    let mut step_before = f64::INFINITY;
    let mut bisections = 0u32;
    for _ in 0..200 {
        let (fx, dfx) = evaluate_with_derivative(p, dp, x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == a_negative {
            a = x;
        } else {
            b = x;
        }
        let newton = x - fx / dfx;
        let newton_step = (newton - x).abs();
        if newton_step <= 2.0 * f64::EPSILON * x.abs() {
            return if newton >= a && newton <= b {
                newton
            } else {
                x
            };
        }
        let next = if newton > a && newton < b && 2.0 * newton_step <= step_before {
            newton
        } else {
            bisections += 1;
            let m = if bisections % 2 == 1 {
                0.5 * a + 0.5 * b
            } else {
                midpoint(a, b)
            };
            if !(m > a && m < b) {
                // a and b are adjacent doubles: x is as close as the format allows.
                return x;
            }
            m
        };
        step_before = step;
        step = (next - x).abs();
        x = next;
    }
    x
}

/// A split point of the bracket `a < b`: zero when it lies inside, the arithmetic midpoint
/// when both ends have one sign and are within a factor 4, else the midpoint of the doubles'
/// ordered bit patterns (about the geometric mean), so that any bracket shrinks to adjacent
/// doubles in at most about 64 splits.
pub(super) fn midpoint(a: f64, b: f64) -> f64 {
    if a < 0.0 && b > 0.0 {
        return 0.0;
    }
    if (a > 0.0 && b < 4.0 * a) || (b < 0.0 && a > 4.0 * b) {
        return a + 0.5 * (b - a);
    }
    // Both ends of one sign (or one of them zero): the keys do not overflow.
    let (ka, kb) = (order_key(a), order_key(b));
    let km = ka + (kb - ka) / 2;
    let bits = if km < 0 { i64::MIN - km } else { km };
    f64::from_bits(bits as u64)
}

/// A monotone map of the doubles to the integers (adjacent doubles map to adjacent keys).
pub(super) fn order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    if bits < 0 { i64::MIN - bits } else { bits }
}
