//! The robust losses of [`Loss`] and their first derivatives.

use super::Loss;

/// `rho(s)` and `rho'(s)` of a squared error `s >= 0` at scale `c` (px).
///
/// The Gauss-Newton model weights each observation by `rho'(s)` (iteratively reweighted
/// least squares); `rho''` is not used.
#[inline]
pub(crate) fn evaluate(loss: Loss, scale_px: f64, s: f64) -> (f64, f64) {
    let c2 = scale_px * scale_px;
    match loss {
        Loss::Squared => (s, 1.0),
        Loss::Huber => {
            if s <= c2 {
                (s, 1.0)
            } else {
                let root = s.sqrt();
                (2.0 * scale_px * root - c2, scale_px / root)
            }
        }
        Loss::Cauchy => {
            let z = s / c2;
            (c2 * z.ln_1p(), 1.0 / (1.0 + z))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences_and_small_errors_are_squared() {
        for loss in [Loss::Squared, Loss::Huber, Loss::Cauchy] {
            for s in [0.01, 0.5, 3.0, 40.0, 1e4] {
                let (_, derivative) = evaluate(loss, 2.0, s);
                let h = 1e-6 * s;
                let numeric =
                    (evaluate(loss, 2.0, s + h).0 - evaluate(loss, 2.0, s - h).0) / (2.0 * h);
                assert!(
                    (numeric - derivative).abs() <= 1e-7 * derivative.abs().max(1e-3),
                    "{loss:?} at {s}: {numeric} vs {derivative}"
                );
            }
            let (value, derivative) = evaluate(loss, 2.0, 1e-10);
            assert!((value - 1e-10).abs() < 1e-19 && (derivative - 1.0).abs() < 1e-10);
        }
        // Huber is continuous with its derivative at s = c^2.
        let (below, _) = evaluate(Loss::Huber, 2.0, 4.0);
        let (above, slope) = evaluate(Loss::Huber, 2.0, 4.0 + 1e-12);
        assert!((below - above).abs() < 1e-11 && (slope - 1.0).abs() < 1e-12);
    }
}
