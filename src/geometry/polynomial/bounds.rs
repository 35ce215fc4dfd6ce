//! Bounds on where the roots of a polynomial can be searched: Fujiwara's bound on every
//! complex root and the magnitude beyond which evaluation could overflow.

/// The magnitude below which evaluating `p` and its derivatives cannot overflow:
/// `(f64::MAX / ((n + 1) n! max_i |a_i|))^(1/n)` (derivative coefficients grow by up to n!).
pub(super) fn overflow_bound(p: &[f64]) -> f64 {
    let n = p.len() - 1;
    let largest = p.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let factorial: f64 = (1..=n).map(|k| k as f64).product();
    (f64::MAX / ((n + 1) as f64 * factorial * largest)).powf(1.0 / n as f64)
}

/// Fujiwara's bound on the moduli of the complex roots of `p` (`a_n != 0`, `n >= 1`),
/// each term `|a_{n-k} / a_n|^(1/k)` rounded up to a power of two (exponent arithmetic
/// instead of `powf`: at most four times the exact bound, still an upper bound).
pub(super) fn fujiwara_bound(p: &[f64]) -> f64 {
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
pub(super) fn ceil_log2(x: f64) -> i32 {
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
