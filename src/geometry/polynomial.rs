//! Real roots of a univariate polynomial of degree at most [`MAX_DEGREE`], without an
//! eigen-solver and without allocation.

mod descartes;
mod sturm;

use std::ops::Deref;

use thiserror::Error;

/// The highest degree [`real_roots`] accepts (the five-point solver needs 10).
pub const MAX_DEGREE: usize = 12;

/// Why [`real_roots`] rejected its input.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PolynomialError {
    #[error("polynomial coefficient {index} is not a finite number")]
    NonFiniteCoefficient { index: usize },
    #[error("polynomial degree {degree} exceeds the supported maximum {MAX_DEGREE}")]
    DegreeTooHigh { degree: usize },
    #[error("root search interval [{lower}, {upper}] is empty or not a number")]
    InvalidInterval { lower: f64, upper: f64 },
}

/// The real roots found by [`real_roots`], sorted ascending; dereferences to `&[f64]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roots {
    values: [f64; MAX_DEGREE],
    len: usize,
}

impl Roots {
    const fn empty() -> Self {
        Self {
            values: [0.0; MAX_DEGREE],
            len: 0,
        }
    }

    fn push(&mut self, x: f64) {
        // At most `degree` roots are ever pushed per level: monotone pieces hold one each.
        if self.len < MAX_DEGREE {
            self.values[self.len] = x;
            self.len += 1;
        }
    }
}

impl Deref for Roots {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// The distinct real roots in `[lower, upper]` of `p(x) = sum_i coefficients[i] x^i`
/// (coefficients in ascending powers: `coefficients[0]` is the constant term).
///
/// `lower` and `upper` may be infinite; the search is then limited to the Fujiwara bound
/// `B = 2 max_k |a_{n-k} / a_n|^(1/k)` (with `a_0 / 2` for `k = n`; each term rounded up to
/// a power of two), which encloses every complex root, and to the magnitude `(f64::MAX / ((n+1) n! max|a_i|))^(1/n)` beyond which
/// evaluation could overflow (about 1e50 for degree 6 and 1e29 for degree 10 with unit
/// coefficients): roots beyond it are not reported. Roots are returned sorted ascending, each once, polished to a few ulps.
///
/// # Method
/// Degree 3 and above: a Sturm sequence isolates the roots by bisection on its sign changes
/// and each isolated root is refined by a bracketed Newton iteration (`polynomial/sturm.rs`,
/// as PoseLib does for the five-point solver); about twice as fast as the critical-point
/// isolation below, which takes over whenever the floating-point Sturm sequence cannot be
/// trusted (multiple or clustered roots, ill-conditioned remainders; the conditions are
/// listed in `sturm.rs`) and for degrees 1 and 2. When both `lower` and `upper` are finite,
/// Descartes' rule of signs on the interval (`polynomial/descartes.rs`) is tried before the
/// sequence: where it proves at most one root (Hartley-Sturm's bounded search, nearly
/// always), that root is refined from the bracket and start the Sturm bisection would use,
/// so the result is the same, at a fraction of the cost.
///
/// Isolation by critical points (the recursive-derivative scheme, e.g. Yuksel, "High-Performance
/// Polynomial Root Finding for Graphics", HPG 2022): between two consecutive real roots of
/// `p'` the polynomial is monotone, so it has at most one root there, found by a bracketed
/// Newton iteration that falls back to bisection. The roots of `p'` come from the same
/// procedure applied to `p''`, down to the linear derivative `p^(n-1)`, solved in closed form.
/// Half the bisections split the bracket at the midpoint of the doubles' ordered bit
/// patterns, so a bracket of any width, even `[-1e300, 1e300]`, shrinks to adjacent
/// doubles in at most about 128 steps.
///
/// A critical point `c` where `|p(c)|` lies within the rounding bound of evaluating `p`
/// (`n eps sum_i |a_i| |c|^i`, half the worst-case bound) is reported as a root: that is a multiple root (or a
/// cluster closer than the coefficients can resolve, about `eps^(1/m)` for multiplicity m),
/// which need not change sign and which Sturm sequences in floating point handle poorly
/// (their remainder chain ends in rounding noise instead of the gcd).
///
/// # Degree drop
/// Leading coefficients that are exactly zero are removed first. A leading coefficient that
/// is merely tiny is kept: it is a genuine root of magnitude about `|a_{n-1} / a_n|` of the
/// polynomial as given, reported if it lies in `[lower, upper]` (callers that treat such a
/// root as "at infinity", like Hartley-Sturm, evaluate their cost there like any other
/// candidate), unless it lies beyond the overflow magnitude above.
///
/// # Errors
/// A non-finite coefficient, a degree above [`MAX_DEGREE`] after the leading zeros are
/// removed, `lower > upper` or a NaN bound. A constant polynomial (including zero) has no
/// isolated roots: the result is empty.
///
/// # Example
/// ```
/// # use trilab::geometry::polynomial::real_roots;
/// // (x - 1)(x + 2)(x - 3) = x^3 - 2x^2 - 5x + 6
/// let roots = real_roots(&[6.0, -5.0, -2.0, 1.0], f64::NEG_INFINITY, f64::INFINITY).unwrap();
/// assert_eq!(roots.len(), 3);
/// assert!((roots[0] + 2.0).abs() < 1e-14 && (roots[2] - 3.0).abs() < 1e-14);
/// ```
pub fn real_roots(coefficients: &[f64], lower: f64, upper: f64) -> Result<Roots, PolynomialError> {
    real_roots_trusting(coefficients, lower, upper, STURM_TRUSTED_ERROR)
}

/// Largest estimated relative error of the Sturm sequence's coefficients that
/// [`real_roots`] still trusts (see `polynomial/sturm.rs`).
pub const STURM_TRUSTED_ERROR: f64 = 1e-7;

/// [`real_roots`] with the Sturm sequence trusted up to an estimated relative coefficient
/// error of `trusted_error` (the estimate is a worst-case first-order bound, so a caller
/// that checks its roots can afford a larger value; see `polynomial/sturm.rs`).
pub fn real_roots_trusting(
    coefficients: &[f64],
    lower: f64,
    upper: f64,
    trusted_error: f64,
) -> Result<Roots, PolynomialError> {
    if let Some(index) = coefficients.iter().position(|a| !a.is_finite()) {
        return Err(PolynomialError::NonFiniteCoefficient { index });
    }
    if !(lower <= upper) {
        return Err(PolynomialError::InvalidInterval { lower, upper });
    }
    let Some(degree) = coefficients.iter().rposition(|&a| a != 0.0) else {
        return Ok(Roots::empty());
    };
    if degree > MAX_DEGREE {
        return Err(PolynomialError::DegreeTooHigh { degree });
    }
    if degree == 0 {
        return Ok(Roots::empty());
    }
    let p = &coefficients[..=degree];
    // A caller's finite interval is usually narrow enough to hold at most one root.
    let bounded = lower.is_finite() && upper.is_finite();
    let bound = fujiwara_bound(p).min(overflow_bound(p));
    let (lo, hi) = (lower.max(-bound), upper.min(bound));
    if !(lo <= hi) {
        return Ok(Roots::empty());
    }
    if degree >= 3
        && let Some(found) = sturm::sturm_roots(p, lo, hi, trusted_error, bounded)
    {
        return Ok(found);
    }
    Ok(critical_point_roots(p, lo, hi))
}

/// The distinct roots in the finite `[lo, hi]` of `p` (degree `n >= 1`, `p[n] != 0`) by
/// critical-point isolation (see [`real_roots`]).
fn critical_point_roots(p: &[f64], lo: f64, hi: f64) -> Roots {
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

/// The root of `p` in `(a, b)`, where `p` is monotone and `p(a)`, `p(b)` have opposite
/// signs (`fa = p(a)`), from `start` inside the bracket: Newton steps kept inside the
/// shrinking bracket, and a bisection whenever Newton would leave the bracket or its step
/// is not at most half the step before last (Newton from far away is only linearly
/// convergent), as in Numerical Recipes' `rtsafe`. Converged when the Newton step is within
/// two ulps of the iterate. Every second bisection splits at [`midpoint`] (which halves
/// the bracket in bit-pattern space, so that any bracket shrinks to adjacent doubles within
/// the 200 iterations), the others at the arithmetic midpoint (the faster cut of an
/// ordinary bracket such as `[0, b]`).
fn bracketed_newton(p: &[f64], dp: &[f64], mut a: f64, mut b: f64, fa: f64, start: f64) -> f64 {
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

/// `(p(x), dp(x))` by Horner, `dp` the coefficients of `p'`.
fn evaluate_with_derivative(p: &[f64], dp: &[f64], x: f64) -> (f64, f64) {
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

/// Horner evaluation.
fn evaluate(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &a| acc * x + a)
}

/// `(p(x), sum_i |a_i| |x|^i)`: the value and the scale of its rounding error.
fn evaluate_with_magnitude(p: &[f64], x: f64) -> (f64, f64) {
    let ax = x.abs();
    p.iter()
        .rev()
        .fold((0.0, 0.0), |(v, m), &a| (v * x + a, m * ax + a.abs()))
}

/// A split point of the bracket `a < b`: zero when it lies inside, the arithmetic midpoint
/// when both ends have one sign and are within a factor 4, else the midpoint of the doubles'
/// ordered bit patterns (about the geometric mean), so that any bracket shrinks to adjacent
/// doubles in at most about 64 splits.
fn midpoint(a: f64, b: f64) -> f64 {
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
fn order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    if bits < 0 { i64::MIN - bits } else { bits }
}

/// The magnitude below which evaluating `p` and its derivatives cannot overflow:
/// `(f64::MAX / ((n + 1) n! max_i |a_i|))^(1/n)` (derivative coefficients grow by up to n!).
fn overflow_bound(p: &[f64]) -> f64 {
    let n = p.len() - 1;
    let largest = p.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let factorial: f64 = (1..=n).map(|k| k as f64).product();
    (f64::MAX / ((n + 1) as f64 * factorial * largest)).powf(1.0 / n as f64)
}

/// Fujiwara's bound on the moduli of the complex roots of `p` (`a_n != 0`, `n >= 1`),
/// each term `|a_{n-k} / a_n|^(1/k)` rounded up to a power of two (exponent arithmetic
/// instead of `powf`: at most four times the exact bound, still an upper bound).
fn fujiwara_bound(p: &[f64]) -> f64 {
    let n = p.len() - 1;
    let lead = p[n].abs();
    let mut exponent: Option<i32> = None;
    for k in 1..=n {
        let mut ratio = p[n - k].abs() / lead;
        if k == n {
            ratio *= 0.5;
        }
        if ratio > 0.0 {
            if !ratio.is_finite() {
                return f64::MAX;
            }
            // ratio <= 2^e, so ratio^(1/k) <= 2^ceil(e / k).
            let e = ceil_log2(ratio);
            let k = k as i32;
            let term = (e + k - 1).div_euclid(k);
            exponent = Some(exponent.map_or(term, |m| m.max(term)));
        }
    }
    match exponent {
        // 2 * 2^e; beyond the double range the bound is the largest double.
        Some(e) if e < 1023 => f64::from_bits(((e.max(-1022) + 1 + 1023) as u64) << 52),
        Some(_) => f64::MAX,
        None => 0.0,
    }
}

/// The least integer `e` with `x <= 2^e`, for a positive finite `x`.
fn ceil_log2(x: f64) -> i32 {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let mantissa = bits & ((1u64 << 52) - 1);
    if biased == 0 {
        // Subnormal: below 2^-1022.
        return -1022;
    }
    let e = biased - 1023;
    if mantissa == 0 { e } else { e + 1 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Ascending coefficients of `scale * prod (x - r_i) * prod (x^2 + b_j x + c_j)`.
    fn from_factors(scale: f64, roots: &[f64], quadratics: &[(f64, f64)]) -> Vec<f64> {
        let mut p = vec![scale];
        let multiply = |p: &[f64], factor: &[f64]| {
            let mut out = vec![0.0; p.len() + factor.len() - 1];
            for (i, &a) in p.iter().enumerate() {
                for (j, &b) in factor.iter().enumerate() {
                    out[i + j] += a * b;
                }
            }
            out
        };
        for &r in roots {
            p = multiply(&p, &[-r, 1.0]);
        }
        for &(b, c) in quadratics {
            p = multiply(&p, &[c, b, 1.0]);
        }
        p
    }

    fn all_roots(p: &[f64]) -> Roots {
        real_roots(p, f64::NEG_INFINITY, f64::INFINITY).unwrap()
    }

    /// Every expected root is within `tolerance` of a found one and vice versa.
    fn assert_matches(found: &[f64], expected: &[f64], tolerance: f64, context: &str) {
        for &e in expected {
            let nearest = found
                .iter()
                .map(|f| (f - e).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= tolerance,
                "{context}: root {e} missed ({found:?}), off {nearest:e}"
            );
        }
        for &f in found {
            let nearest = expected
                .iter()
                .map(|e| (f - e).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= tolerance,
                "{context}: spurious root {f} (expected {expected:?})"
            );
        }
        assert!(
            found.windows(2).all(|w| w[0] < w[1]),
            "{context}: not sorted: {found:?}"
        );
    }

    #[test]
    fn random_well_separated_roots_are_all_found_with_complex_pairs_ignored() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for trial in 0..2000 {
            let real_count = rng.random_range(1..=8usize);
            let pairs = rng.random_range(0..=(10 - real_count) / 2);
            let mut roots: Vec<f64> = Vec::new();
            while roots.len() < real_count {
                let r = rng.random_range(-10.0..10.0);
                if roots.iter().all(|&q: &f64| (q - r).abs() > 0.2) {
                    roots.push(r);
                }
            }
            roots.sort_by(f64::total_cmp);
            let quadratics: Vec<(f64, f64)> = (0..pairs)
                .map(|_| {
                    let (re, im): (f64, f64) =
                        (rng.random_range(-10.0..10.0), rng.random_range(0.5..5.0));
                    (-2.0 * re, re * re + im * im)
                })
                .collect();
            let scale = 10f64.powf(rng.random_range(-6.0..6.0))
                * if rng.random::<bool>() { 1.0 } else { -1.0 };
            let p = from_factors(scale, &roots, &quadratics);
            let found = all_roots(&p);
            assert_eq!(
                found.len(),
                roots.len(),
                "trial {trial}: {found:?} vs {roots:?}"
            );
            assert_matches(&found, &roots, 1e-7, &format!("trial {trial}"));
        }
    }

    #[test]
    fn sturm_and_critical_point_isolation_agree_and_the_fallback_is_exercised() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut fast, mut fallback) = (0, 0);
        for trial in 0..3000 {
            let degree = rng.random_range(3..=MAX_DEGREE);
            let p: Vec<f64> = (0..=degree)
                .map(|_| rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..=3)))
                .collect();
            let bound = fujiwara_bound(&p).min(overflow_bound(&p));
            let reference = critical_point_roots(&p, -bound, bound);
            match sturm::sturm_roots(&p, -bound, bound, STURM_TRUSTED_ERROR, false) {
                Some(found) => {
                    fast += 1;
                    assert_eq!(found.len(), reference.len(), "trial {trial}: {p:?}");
                    for (f, r) in found.iter().zip(reference.iter()) {
                        assert!(
                            (f - r).abs() <= 1e-9 * r.abs().max(1.0),
                            "trial {trial}: {found:?} vs {reference:?}"
                        );
                    }
                }
                None => fallback += 1,
            }
        }
        // Degrees up to 12 with coefficients over six decades: about half are trusted to
        // the Sturm path (1663 of 3000 when written), the rest exercise the fallback.
        assert!(
            fast > 1500 && fallback > 1000,
            "{fast} fast, {fallback} fallback"
        );
        // A double root: the exact sequence ends early, so the fallback decides.
        let double = from_factors(1.0, &[0.7, 0.7, -2.0], &[]);
        assert!(sturm::sturm_roots(&double, -10.0, 10.0, STURM_TRUSTED_ERROR, false).is_none());
    }

    #[test]
    fn the_descartes_shortcut_finds_the_same_roots_as_the_sturm_sequence() {
        // Random polynomials on random sub-intervals: wherever both paths answer, the roots
        // are the same doubles (same bracket, same start, same Newton iteration).
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (mut shortcut, mut compared) = (0, 0);
        for trial in 0..5000 {
            let degree = rng.random_range(3..=8);
            let p: Vec<f64> = (0..=degree).map(|_| rng.random_range(-1.0..1.0)).collect();
            let centre = rng.random_range(-2.0..2.0);
            let half = 10f64.powf(rng.random_range(-4.0..0.5));
            let (lo, hi) = (centre - half, centre + half);
            let sequence = sturm::sturm_roots(&p, lo, hi, STURM_TRUSTED_ERROR, false);
            let bounded = sturm::sturm_roots(&p, lo, hi, STURM_TRUSTED_ERROR, true);
            if descartes::roots_at_most_one(&p, lo, hi).is_some() {
                shortcut += 1;
            }
            if let (Some(a), Some(b)) = (sequence, bounded) {
                compared += 1;
                assert_eq!(&a[..], &b[..], "trial {trial}: {p:?} on [{lo}, {hi}]");
            }
        }
        assert!(
            shortcut > 2500 && compared > 4000,
            "{shortcut} shortcuts, {compared} compared"
        );
    }

    #[test]
    fn roots_of_low_degree_are_exact_to_a_few_ulps() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..1000 {
            let mut roots = [
                rng.random_range(-100.0..100.0),
                rng.random_range(-100.0..100.0),
                rng.random_range(-100.0..100.0),
            ];
            roots.sort_by(f64::total_cmp);
            if roots[1] - roots[0] < 1.0 || roots[2] - roots[1] < 1.0 {
                continue;
            }
            let found = all_roots(&from_factors(1.0, &roots, &[]));
            assert_matches(&found, &roots, 1e-12 * 100.0, "cubic");
        }
    }

    #[test]
    fn wilkinson_polynomial_of_degree_ten() {
        let roots: Vec<f64> = (1..=10).map(f64::from).collect();
        let found = all_roots(&from_factors(1.0, &roots, &[]));
        assert_eq!(found.len(), 10);
        assert_matches(&found, &roots, 1e-8, "wilkinson 10");
    }

    #[test]
    fn clustered_roots_are_separated_down_to_their_conditioning() {
        // Pairs: the polynomial dips by about K gap^2 / 4 between them, far above rounding.
        for (gap, tolerance) in [(1e-3, 1e-12), (1e-4, 1e-11), (1e-5, 1e-10), (1e-6, 1e-9)] {
            let roots = [-3.0, 1.0, 1.0 + gap, 4.0];
            let found = all_roots(&from_factors(2.5, &roots, &[(0.0, 1.0)]));
            assert_eq!(found.len(), 4, "gap {gap}: {found:?}");
            assert_matches(&found, &roots, tolerance, &format!("pair gap {gap}"));
        }
        // A triple cluster dips by only about K gap^3: resolvable at 1e-3, not at 1e-5.
        let roots = [-3.0, 1.0, 1.001, 1.002, 4.0];
        let found = all_roots(&from_factors(2.5, &roots, &[(0.0, 1.0)]));
        assert_eq!(found.len(), 5, "{found:?}");
        assert_matches(&found, &roots, 1e-9, "triple cluster");
    }

    #[test]
    fn multiple_roots_are_found_within_their_conditioning() {
        // (x - 2)^2 (x + 1)^3 (x - 0.5) (x^2 + 1): the double root does not change sign.
        let p = from_factors(1.0, &[2.0, 2.0, -1.0, -1.0, -1.0, 0.5], &[(0.0, 1.0)]);
        let found = all_roots(&p);
        // A root of multiplicity m moves by about eps^(1/m) under rounding.
        assert_matches(&found, &[-1.0, 0.5, 2.0], 2e-5, "multiple");
        // A double root alone, which touches zero without crossing it.
        let found = all_roots(&from_factors(-3.0, &[0.7, 0.7], &[]));
        assert_matches(&found, &[0.7], 1e-7, "double");
        let found = all_roots(&from_factors(1.0, &[1.5; 4], &[(2.0, 5.0)]));
        assert_matches(&found, &[1.5], 1e-3, "quadruple");
        assert!(!found.is_empty());
    }

    #[test]
    fn polynomials_without_real_roots_give_none() {
        assert!(all_roots(&[1.0, 0.0, 1.0]).is_empty());
        assert!(
            all_roots(&from_factors(
                1.0,
                &[],
                &[(0.1, 1.0), (-3.0, 2.3), (0.0, 1e-6)]
            ))
            .is_empty()
        );
        assert!(
            all_roots(&[0.0, 0.0]).is_empty()
                && all_roots(&[4.0]).is_empty()
                && all_roots(&[]).is_empty()
        );
    }

    #[test]
    fn exactly_zero_leading_coefficients_drop_the_degree() {
        let mut p = from_factors(1.0, &[-2.0, 0.5, 3.0], &[]);
        p.extend([0.0, 0.0]);
        assert_matches(&all_roots(&p), &[-2.0, 0.5, 3.0], 1e-13, "trailing zeros");
        // Degree 14 written with zero leading coefficients is accepted.
        p.resize(15, 0.0);
        assert_eq!(all_roots(&p).len(), 3);
    }

    #[test]
    fn tiny_leading_coefficients_keep_the_finite_roots_and_give_one_huge_root() {
        for lead in [1e-10, 1e-16, 1e-40, 1e-300] {
            // 1e300 is beyond the overflow magnitude of degree 6: not reported.
            let expected = if lead < 1e-100 { 3 } else { 4 };
            let mut p = from_factors(1.0, &[-2.0, 0.5, 3.0], &[(1.0, 1.0)]);
            p.push(lead);
            let bounded = real_roots(&p, -100.0, 100.0).unwrap();
            // The tiny term itself moves the finite roots by about lead x^n / p'(x).
            let tolerance = 1e-12 + 100.0 * lead;
            assert_matches(
                &bounded,
                &[-2.0, 0.5, 3.0],
                tolerance,
                &format!("lead {lead}"),
            );
            let all = all_roots(&p);
            // The extra root is near -a_{n-1} / a_n = -1 / lead.
            assert_eq!(all.len(), expected, "lead {lead}: {all:?}");
            if expected == 4 {
                let huge = all[0];
                assert!(((huge * lead) + 1.0).abs() < 1e-6, "lead {lead}: {huge:e}");
            } else {
                assert_matches(&all, &[-2.0, 0.5, 3.0], 1e-12, "beyond overflow");
            }
        }
    }

    #[test]
    fn search_interval_is_respected_and_closed() {
        let p = from_factors(1.0, &[-2.0, 0.5, 3.0], &[]);
        assert_matches(
            &real_roots(&p, 0.0, 10.0).unwrap(),
            &[0.5, 3.0],
            1e-14,
            "half line",
        );
        assert_matches(
            &real_roots(&p, -2.0, 0.5).unwrap(),
            &[-2.0, 0.5],
            1e-14,
            "closed ends",
        );
        assert!(real_roots(&p, 0.6, 2.9).unwrap().is_empty());
        assert_eq!(real_roots(&p, 1.0, 1.0).unwrap().len(), 0);
    }

    #[test]
    fn invalid_input_is_an_error() {
        assert_eq!(
            real_roots(&[1.0, f64::NAN], 0.0, 1.0),
            Err(PolynomialError::NonFiniteCoefficient { index: 1 })
        );
        assert_eq!(
            real_roots(&[1.0; 14], 0.0, 1.0),
            Err(PolynomialError::DegreeTooHigh { degree: 13 })
        );
        assert!(matches!(
            real_roots(&[1.0, 1.0], 1.0, 0.0),
            Err(PolynomialError::InvalidInterval { .. })
        ));
        assert!(real_roots(&[1.0, 1.0], f64::NAN, 0.0).is_err());
        assert_eq!(
            PolynomialError::DegreeTooHigh { degree: 13 }.to_string(),
            "polynomial degree 13 exceeds the supported maximum 12"
        );
    }
}
