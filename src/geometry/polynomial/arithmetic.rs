//! Arithmetic on polynomials as ascending coefficients (`p[i]` multiplies `x^i`):
//! evaluation by Horner's scheme, with the scale of its rounding error or with the
//! derivative, and products.

/// Horner evaluation.
pub(super) fn evaluate(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &a| acc * x + a)
}

/// `(p(x), sum_i |a_i| |x|^i)`: the value and the scale of its rounding error.
pub(super) fn evaluate_with_magnitude(p: &[f64], x: f64) -> (f64, f64) {
    let ax = x.abs();
    p.iter()
        .rev()
        .fold((0.0, 0.0), |(v, m), &a| (v * x + a, m * ax + a.abs()))
}

/// `(p(x), dp(x))` by Horner, `dp` the coefficients of `p'`.
pub(super) fn evaluate_with_derivative(p: &[f64], dp: &[f64], x: f64) -> (f64, f64) {
    // One loop for both Horner chains (the same operations as two `evaluate` calls, so the
    // same results): their latencies overlap.
    let n = dp.len();
    let mut value = p[n];
    let mut slope = 0.0;
    for i in (0..n).rev() {
        value = value * x + p[i];
        slope = slope * x + dp[i];
    }
    (value, slope)
}

/// Coefficients (ascending powers) of the product `a * b`, written to
/// `out[..a.len() + b.len() - 1]` (the rest of `out` is zeroed); allocation-free, for
/// building polynomials in hot paths.
///
/// # Panics
/// When `out` is shorter than `a.len() + b.len() - 1` (a programming error, not input).
pub fn multiply(a: &[f64], b: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
}
