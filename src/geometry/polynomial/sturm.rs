//! Root isolation by a Sturm sequence: the fast path of [`super::real_roots`].

use super::arithmetic::evaluate;
use super::descartes::roots_at_most_one;
use super::newton::{bracketed_newton, midpoint};
use super::roots::{MAX_DEGREE, Roots};

/// Bisection splits allowed before a cluster is declared unresolvable here.
const MAX_SPLITS: usize = 400;

/// The distinct real roots of `p` (degree `n >= 3`, `p[n] != 0`, ascending coefficients)
/// in the finite interval `[lo, hi]`, or `None` when the Sturm sequence cannot be trusted
/// and the caller must use the critical-point isolation instead.
///
/// # Method
/// The Sturm sequence `f_0 = p`, `f_1 = p'`, `f_{k+1} = -rem(f_{k-1}, f_k)` (each member
/// scaled to unit largest coefficient, which keeps its signs). By Sturm's theorem the number
/// of distinct roots in `(a, b]` is `V(a) - V(b)`, `V` the sign changes along the sequence.
/// `[lo, hi]` is bisected (at [`midpoint`], so that huge brackets shrink geometrically)
/// until every piece holds at most one root; a piece with one root whose ends have opposite
/// signs is refined by the same bracketed Newton iteration as the critical-point method.
/// When the caller bounded the interval (`bounded`), Descartes' rule of signs is tried
/// first (`descartes.rs`): where it proves at most one root, the sequence is not built.
///
/// # Reference
/// Sturm (1829); the bisection-on-sign-changes design of PoseLib (Larsson et al.,
/// `sturm.h`), used there for the five-point solver.
///
/// # When the sequence is not trusted (`None`)
/// Every remainder step amplifies the relative error of the coefficients by its
/// cancellation `(|f_{k-1}| + |q_k| |f_k|) / |f_{k+1}|` (max norms). Multiple roots (the
/// exact sequence ends early in their gcd), clusters of roots and ill-conditioned
/// polynomials show up as a large amplification: above `trusted_error` (the caller's, by
/// default [`super::STURM_TRUSTED_ERROR`]) the result would
/// rest on rounding noise. Also: a remainder that drops more than one degree, a piece that
/// cannot be split further while holding two or more roots, a one-root piece without a
/// sign change (a root within rounding of a split point), a root exactly at `lo` or `hi`.
/// These are the inputs the critical-point isolation handles by design.
pub(super) fn sturm_roots(
    p: &[f64],
    lo: f64,
    hi: f64,
    trusted_error: f64,
    bounded: bool,
) -> Option<Roots> {
    let n = p.len() - 1;
    debug_assert!((3..=MAX_DEGREE).contains(&n) && p[n] != 0.0 && lo <= hi);
    // p(s x) with s a power of two (exact): roots of unit magnitude on average.
    let s = root_scale(p);
    let mut q = [0.0; MAX_DEGREE + 1];
    let mut power = 1.0;
    for i in 0..=n {
        q[i] = p[i] * power;
        power *= s;
        if !(q[i].is_finite() && (p[i] == 0.0 || q[i].is_normal())) {
            return None;
        }
    }
    let p = &q[..=n];
    let (lo, hi) = (lo / s, hi / s);
    if bounded && let Some(roots) = at_most_one_root(p, lo, hi, s) {
        return Some(roots);
    }
    let sequence = Sequence::new(p, trusted_error)?;
    let mut roots = Roots::empty();
    let (f_lo, f_hi) = (evaluate(p, lo), evaluate(p, hi));
    if f_lo == 0.0 || f_hi == 0.0 {
        return None;
    }
    let (v_lo, v_hi) = (sequence.sign_changes(lo), sequence.sign_changes(hi));
    if v_lo < v_hi {
        return None;
    }
    // Pieces (a, b] still to split, with V(a), V(b); the leftmost on top of the stack.
    let mut stack = [(0.0, 0.0, 0usize, 0usize); MAX_DEGREE + 1];
    let mut depth = 0;
    stack[depth] = (lo, hi, v_lo, v_hi);
    depth += 1;
    let mut splits = 0;
    while depth > 0 {
        depth -= 1;
        let (a, b, va, vb) = stack[depth];
        match va - vb {
            0 => {}
            1 => {
                let (fa, fb) = (evaluate(p, a), evaluate(p, b));
                if fb == 0.0 {
                    roots.push(b * s);
                } else if fa != 0.0 && (fa < 0.0) != (fb < 0.0) {
                    let start = split(a, b);
                    roots.push(bracketed_newton(p, &sequence.derivative[..n], a, b, fa, start) * s);
                } else {
                    return None;
                }
            }
            _ => {
                let m = split(a, b);
                splits += 1;
                if !(m > a && m < b) || splits > MAX_SPLITS || depth + 2 > stack.len() {
                    return None;
                }
                let vm = sequence.sign_changes(m);
                if vm > va || vm < vb {
                    return None;
                }
                // Only pieces holding a root are kept: the stack never exceeds the degree.
                for piece in [(m, b, vm, vb), (a, m, va, vm)] {
                    if piece.2 > piece.3 {
                        stack[depth] = piece;
                        depth += 1;
                    }
                }
            }
        }
    }
    Some(roots)
}

/// The roots of the scaled `p` in `[lo, hi]` when Descartes' rule proves the interval holds
/// none or one (most narrow intervals), without building the sequence: the same
/// bracketed Newton iteration, from the same bracket and start, as a one-root piece of the
/// Sturm bisection, so the same root. `None` when the rule does not decide or the ends'
/// signs disagree with its count.
fn at_most_one_root(p: &[f64], lo: f64, hi: f64, s: f64) -> Option<Roots> {
    let count = roots_at_most_one(p, lo, hi)?;
    let (f_lo, f_hi) = (evaluate(p, lo), evaluate(p, hi));
    if f_lo == 0.0 || f_hi == 0.0 || ((f_lo < 0.0) != (f_hi < 0.0)) != (count == 1) {
        return None;
    }
    let mut roots = Roots::empty();
    if count == 1 {
        let n = p.len() - 1;
        let mut derivative = [0.0; MAX_DEGREE];
        for i in 0..n {
            derivative[i] = (i + 1) as f64 * p[i + 1];
        }
        let start = split(lo, hi);
        roots.push(bracketed_newton(p, &derivative[..n], lo, hi, f_lo, start) * s);
    }
    Some(roots)
}

/// Magnitude (of the scaled variable) up to which pieces are split at their arithmetic
/// midpoint; wider pieces are split at [`midpoint`] (about the geometric mean).
const ARITHMETIC_SPLIT: f64 = 1e4;

/// The split point of the piece `a < b`.
fn split(a: f64, b: f64) -> f64 {
    if a.abs().max(b.abs()) <= ARITHMETIC_SPLIT {
        a + 0.5 * (b - a)
    } else {
        midpoint(a, b)
    }
}

/// A power of two near the geometric mean of the root magnitudes, `|a_j / a_n|^(1/(n - j))`
/// with `a_j` the lowest non-zero coefficient.
fn root_scale(p: &[f64]) -> f64 {
    let n = p.len() - 1;
    let j = p.iter().position(|&a| a != 0.0).unwrap_or(0);
    if j == n {
        return 1.0;
    }
    let exponent = ((p[j].abs().log2() - p[n].abs().log2()) / (n - j) as f64).round();
    2f64.powi(exponent.clamp(-1000.0, 1000.0) as i32)
}

/// A Sturm sequence: member `k` has degree `n - k` and ascending coefficients
/// `members[k][..=n - k]`.
struct Sequence {
    members: [[f64; MAX_DEGREE + 1]; MAX_DEGREE + 1],
    degree: usize,
    /// `p'` unscaled, for the Newton refinement.
    derivative: [f64; MAX_DEGREE],
}

impl Sequence {
    fn new(p: &[f64], trusted_error: f64) -> Option<Self> {
        let n = p.len() - 1;
        let mut members = [[0.0; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        let mut derivative = [0.0; MAX_DEGREE];
        for i in 0..n {
            derivative[i] = (i + 1) as f64 * p[i + 1];
        }
        members[0][..=n].copy_from_slice(p);
        normalise(&mut members[0][..=n]);
        members[1][..n].copy_from_slice(&derivative[..n]);
        normalise(&mut members[1][..n]);
        let mut error = 0.0f64;
        for k in 1..n {
            // f_{k-1} (degree m + 1) = (alpha x + beta) f_k (degree m) - f_{k+1}.
            let m = n - k;
            let (head, tail) = members.split_at_mut(k + 1);
            let (a, b, next) = (&head[k - 1], &head[k], &mut tail[0]);
            let alpha = a[m + 1] / b[m];
            let beta = (a[m] - alpha * b[m - 1]) / b[m];
            let mut largest = 0.0f64;
            for i in 0..m {
                let below = if i > 0 { b[i - 1] } else { 0.0 };
                next[i] = -(a[i] - alpha * below - beta * b[i]);
                largest = largest.max(next[i].abs());
            }
            // a and b have unit max norm.
            let amplification = (1.0 + alpha.abs() + beta.abs()) / largest;
            error = amplification * (error + f64::EPSILON);
            if !(error <= trusted_error) || !(next[m - 1].abs() > trusted_error * largest) {
                return None;
            }
            normalise(&mut next[..m]);
        }
        Some(Self {
            members,
            degree: n,
            derivative,
        })
    }

    /// Sign changes along the sequence at `x` (zeros skipped).
    fn sign_changes(&self, x: f64) -> usize {
        let mut changes = 0;
        let mut previous = 0.0;
        for k in 0..=self.degree {
            let value = evaluate(&self.members[k][..=self.degree - k], x);
            if value != 0.0 {
                if previous != 0.0 && (value < 0.0) != (previous < 0.0) {
                    changes += 1;
                }
                previous = value;
            }
        }
        changes
    }
}

/// Scales `p` to unit largest coefficient magnitude (a positive factor: signs are kept).
fn normalise(p: &mut [f64]) {
    let largest = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if largest > 0.0 {
        let inverse = 1.0 / largest;
        p.iter_mut().for_each(|v| *v *= inverse);
    }
}
