//! Root counting on an interval by Descartes' rule of signs: the shortcut of
//! [`super::sturm`] for intervals that hold at most one root.

use super::roots::MAX_DEGREE;

/// The number of roots of `p` (degree `n >= 1`, ascending coefficients) in the open
/// interval `(lo, hi)` when Descartes' rule of signs proves it is 0 or 1; `None` when the
/// rule allows more, or when a coefficient's sign is not certain in floating point.
///
/// # Method
/// `x = lo + (hi - lo) / (1 + y)` maps `y` in `(0, inf)` onto `(lo, hi)`, and
/// `q(y) = (1 + y)^n p(x)` has as many positive roots as `p` has in `(lo, hi)`.
/// By Descartes' rule the number of positive roots of `q` is the number `V` of sign changes
/// of its coefficients minus an even number, so `V = 0` proves no root and `V = 1` exactly
/// one (a simple root, hence a sign change of `p`). The coefficients come from two Taylor
/// shifts: `r(z) = p(lo + (hi - lo) z)` (a shift by `lo`, then a scaling), and
/// `q(y) = R(1 + y)` with `R(u) = u^n r(1 / u)` the reversed `r`. The leading
/// coefficient of `q` is `p(lo)` (evaluated by the same operations as Horner's scheme),
/// the constant one `r(1)`, about `p(hi)`.
///
/// # Rounding
/// The same operations on `|p_i|` and `|lo|` bound the magnitude of the terms summed into
/// each coefficient; at most `4n + 1` roundings lie on any path, so a coefficient smaller
/// than `4 (n + 1) eps` times its magnitude has no certain sign and the answer is `None`
/// (exact zeros included).
///
/// # Reference
/// Descartes (1637); the interval transform of the Vincent-Collins-Akritas method
/// (Collins and Akritas, "Polynomial real root isolation using Descartes' rule of signs",
/// SYMSAC 1976).
pub(super) fn roots_at_most_one(p: &[f64], lo: f64, hi: f64) -> Option<usize> {
    let n = p.len() - 1;
    let width = hi - lo;
    if !(width > 0.0 && width.is_finite() && lo.is_finite()) {
        return None;
    }
    let (mut c, mut m) = ([0.0; MAX_DEGREE + 1], [0.0; MAX_DEGREE + 1]);
    let (c, m) = (&mut c[..=n], &mut m[..=n]);
    for ((c, m), &a) in c.iter_mut().zip(m.iter_mut()).zip(p) {
        (*c, *m) = (a, a.abs());
    }
    // c(z) = p(z + lo): pass i is Horner's scheme on c[i..] (c[j] += lo c[j + 1], downwards).
    let magnitude_lo = lo.abs();
    for i in 0..n {
        taylor_pass(&mut c[i..], lo);
        taylor_pass(&mut m[i..], magnitude_lo);
    }
    // r(z) = c(width z), reversed.
    let mut power = 1.0;
    for (c, m) in c.iter_mut().zip(m.iter_mut()) {
        *c *= power;
        *m *= power;
        power *= width;
    }
    c.reverse();
    m.reverse();
    // q(y) = R(y + 1).
    for i in 0..n {
        taylor_pass(&mut c[i..], 1.0);
        taylor_pass(&mut m[i..], 1.0);
    }
    let tolerance = 4.0 * (n + 1) as f64 * f64::EPSILON;
    let mut changes = 0;
    let mut previous_negative = None;
    for (&c, &m) in c.iter().zip(m.iter()) {
        if !(c.abs() > tolerance * m) {
            return None;
        }
        if previous_negative.is_some_and(|negative| negative != (c < 0.0)) {
            changes += 1;
            if changes > 1 {
                return None;
            }
        }
        previous_negative = Some(c < 0.0);
    }
    Some(changes)
}

/// One pass of the Taylor shift by `x`: `a[j] += x a[j + 1]` for `j` from the top down.
#[inline(always)]
fn taylor_pass(a: &mut [f64], x: f64) {
    if let Some((&mut top, rest)) = a.split_last_mut() {
        let mut above = top;
        for v in rest.iter_mut().rev() {
            *v += x * above;
            above = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Coefficients of `prod (x - r_i)`.
    fn from_roots(roots: &[f64]) -> Vec<f64> {
        let mut p = vec![1.0];
        for &r in roots {
            let mut next = vec![0.0; p.len() + 1];
            for (i, &a) in p.iter().enumerate() {
                next[i + 1] += a;
                next[i] -= r * a;
            }
            p = next;
        }
        p
    }

    #[test]
    fn counts_zero_or_one_root_and_declines_otherwise() {
        let p = from_roots(&[-3.0, 0.5, 2.0, 7.0]);
        assert_eq!(roots_at_most_one(&p, 0.0, 1.0), Some(1));
        assert_eq!(roots_at_most_one(&p, 0.6, 1.9), Some(0));
        assert_eq!(roots_at_most_one(&p, 3.0, 6.0), Some(0));
        assert_eq!(roots_at_most_one(&p, -4.0, -2.0), Some(1));
        assert_eq!(roots_at_most_one(&p, 0.0, 3.0), None);
        // A root at an end: p(lo) = 0 has no certain sign.
        assert_eq!(roots_at_most_one(&p, 0.5, 1.0), None);
    }

    #[test]
    fn never_contradicts_the_true_root_count() {
        // Degree-6 polynomials with known real roots and a complex pair, random intervals:
        // whenever a count is returned it is the true one.
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let mut next = || rng.random_range(-1.0..1.0);
        let (mut answered, mut cases) = (0, 0);
        for _ in 0..20_000 {
            let roots: Vec<f64> = (0..4).map(|_| 3.0 * next()).collect();
            let mut p = from_roots(&roots);
            // Times (x - a)^2 + b^2: no further real root.
            let (a, b) = (3.0 * next(), 0.01 + next().abs());
            let quadratic = [a * a + b * b, -2.0 * a, 1.0];
            let mut product = vec![0.0; p.len() + 2];
            for (i, &x) in p.iter().enumerate() {
                for (j, &y) in quadratic.iter().enumerate() {
                    product[i + j] += x * y;
                }
            }
            p = product;
            let (u, v) = (3.5 * next(), 3.5 * next());
            let (lo, hi) = (u.min(v), u.max(v));
            let inside = roots.iter().filter(|&&r| r > lo && r < hi).count();
            cases += 1;
            if let Some(count) = roots_at_most_one(&p, lo, hi) {
                answered += 1;
                assert_eq!(count, inside, "roots {roots:?} in ({lo}, {hi})");
            }
        }
        assert!(answered > cases / 3, "answered {answered} of {cases}");
    }
}
