//! The real roots of a polynomial: the Sturm sequence where it can be trusted, the
//! critical-point isolation elsewhere.

use super::bounds::{fujiwara_bound, overflow_bound};
use super::critical_points::critical_point_roots;
use super::roots::{MAX_DEGREE, PolynomialError, Roots};
use super::sturm;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polynomial::bounds::{fujiwara_bound, overflow_bound};
    use crate::geometry::polynomial::critical_points::critical_point_roots;
    use crate::geometry::polynomial::{descartes, sturm};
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
        // the Sturm path (1663 of these 3000), the rest exercise the fallback.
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
