//! Radial distortion: COLMAP's SIMPLE_RADIAL (`f, cx, cy, k`) and RADIAL
//! (`f, cx, cy, k1, k2`), and the radial factor every distorted model shares.
//!
//! COLMAP (`src/colmap/sensor/models.h`) distorts the normalised image point
//! `m = (x / z, y / z)` as `m_d = (1 + k1 r^2 + k2 r^4) m`, `r = |m|`, then
//! `pixel = f m_d + (cx, cy)`.

use crate::geometry::polynomial::{multiply, real_roots};

/// The radial factor `g(rho) = N(rho) / D(rho)` of a distortion `m_d = g(|m|^2) m + ...`,
/// `N = 1 + n1 rho + n2 rho^2 + n3 rho^3 + n4 rho^4` and `D = 1 + d1 rho + d2 rho^2 + d3 rho^3`
/// (`D = 1` unless rational: OpenCV's `(1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)`).
///
/// `rho` is the squared radius of the ideal point: `|m|^2` for perspective models and the
/// squared angle off axis `theta^2` for fisheye models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RadialFactor {
    numerator: [f64; 4],
    denominator: [f64; 3],
    rational: bool,
}

/// The first fold of a radial distortion: where `s g(s^2)` stops increasing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ValidField {
    /// Largest squared ideal radius of the one-to-one part (exclusive); may be infinite.
    pub(super) rho: f64,
    /// Its distorted radius `s g(s^2)` at `s = sqrt(rho)` (exclusive); may be infinite.
    pub(super) distorted_radius: f64,
}

impl RadialFactor {
    /// `g = 1 + k1 rho + k2 rho^2 + k3 rho^3 + k4 rho^4`.
    pub(super) fn polynomial(k: [f64; 4]) -> Self {
        Self {
            numerator: k,
            denominator: [0.0; 3],
            rational: false,
        }
    }

    /// `g = (1 + n1 rho + n2 rho^2 + n3 rho^3) / (1 + d1 rho + d2 rho^2 + d3 rho^3)`.
    pub(super) fn rational(numerator: [f64; 3], denominator: [f64; 3]) -> Self {
        Self {
            numerator: [numerator[0], numerator[1], numerator[2], 0.0],
            denominator,
            rational: denominator != [0.0; 3],
        }
    }

    /// `g(rho)`.
    #[inline]
    pub(super) fn value(&self, rho: f64) -> f64 {
        let [n1, n2, n3, n4] = self.numerator;
        let n = 1.0 + rho * (n1 + rho * (n2 + rho * (n3 + rho * n4)));
        if self.rational {
            let [d1, d2, d3] = self.denominator;
            // n * (1 / d), as in `value_and_slope`, so both round alike.
            n * (1.0 / (1.0 + rho * (d1 + rho * (d2 + rho * d3))))
        } else {
            n
        }
    }

    /// `(g(rho), dg / drho)`.
    #[inline]
    pub(super) fn value_and_slope(&self, rho: f64) -> (f64, f64) {
        let [n1, n2, n3, n4] = self.numerator;
        let n = 1.0 + rho * (n1 + rho * (n2 + rho * (n3 + rho * n4)));
        let dn = n1 + rho * (2.0 * n2 + rho * (3.0 * n3 + rho * (4.0 * n4)));
        if self.rational {
            let [d1, d2, d3] = self.denominator;
            let d = 1.0 + rho * (d1 + rho * (d2 + rho * d3));
            let dd = d1 + rho * (2.0 * d2 + rho * (3.0 * d3));
            let inv = 1.0 / d;
            let g = n * inv;
            (g, (dn - g * dd) * inv)
        } else {
            (n, dn)
        }
    }

    /// The one-to-one part of the radial map `s -> s g(s^2)` for `s^2 < rho_cap`.
    ///
    /// # Method
    /// `d/ds [s g(s^2)] = g + 2 rho g'`, whose sign is that of the polynomial
    /// `(N + 2 rho N') D - 2 rho N D'` (`N + 2 rho N'` alone when `D = 1`); the valid field
    /// ends at its smallest positive root or at the smallest positive root of `D` (a pole),
    /// whichever comes first (roots by [`real_roots`]). A double root (the slope touching 0)
    /// counts as a fold.
    pub(super) fn valid_field(&self, rho_cap: f64) -> ValidField {
        let [n1, n2, n3, n4] = self.numerator;
        let slope_of_n_rho = [1.0, 3.0 * n1, 5.0 * n2, 7.0 * n3, 9.0 * n4];
        let mut rho = rho_cap;
        let mut first_root = |coefficients: &[f64]| {
            // The coefficients are finite (checked when the model is built), so this
            // cannot fail; an error would only drop the bound, caught by the round trip.
            if let Ok(roots) = real_roots(coefficients, 0.0, rho)
                && let Some(&root) = roots.iter().find(|&&r| r > 0.0)
            {
                rho = rho.min(root);
            }
        };
        if self.rational {
            let [d1, d2, d3] = self.denominator;
            let d = [1.0, d1, d2, d3];
            let two_rho_slope_d = [0.0, 2.0 * d1, 4.0 * d2, 6.0 * d3];
            let n = [1.0, n1, n2, n3, n4];
            let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
            multiply(&slope_of_n_rho, &d, &mut a);
            multiply(&n, &two_rho_slope_d, &mut b);
            let sign_of_slope: [f64; 8] = std::array::from_fn(|i| a[i] - b[i]);
            first_root(&sign_of_slope);
            first_root(&d);
        } else {
            first_root(&slope_of_n_rho);
        }
        let distorted_radius = if rho.is_finite() {
            let r = rho.sqrt() * self.value(rho);
            if r.is_finite() && r > 0.0 {
                r
            } else {
                f64::INFINITY
            }
        } else {
            f64::INFINITY
        };
        ValidField {
            rho,
            distorted_radius,
        }
    }
}

/// Parameter names of SIMPLE_RADIAL, in COLMAP's order.
pub(super) const SIMPLE_RADIAL_PARAMS: &[&str] = &["f", "cx", "cy", "k"];
/// Parameter names of RADIAL, in COLMAP's order.
pub(super) const RADIAL_PARAMS: &[&str] = &["f", "cx", "cy", "k1", "k2"];

/// The radial factor of SIMPLE_RADIAL or RADIAL from the params after `f, cx, cy`.
pub(super) fn radial_factor(extra_params: &[f64]) -> RadialFactor {
    let k2 = extra_params.get(1).copied().unwrap_or(0.0);
    RadialFactor::polynomial([extra_params[0], k2, 0.0, 0.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_and_value_agree_with_finite_differences() {
        let factors = [
            RadialFactor::polynomial([-0.2, 0.05, -0.003, 0.0004]),
            RadialFactor::rational([0.217, 0.0105, 0.0011], [0.5, 0.06, 0.004]),
        ];
        for g in factors {
            for rho in [0.0, 0.3, 1.2] {
                let h = 1e-6;
                let numeric = (g.value(rho + h) - g.value(rho - h)) / (2.0 * h);
                let (value, slope) = g.value_and_slope(rho);
                assert_eq!(value, g.value(rho));
                assert!((slope - numeric).abs() < 1e-9, "{slope} vs {numeric}");
            }
        }
    }

    #[test]
    fn the_valid_field_ends_at_the_fold() {
        // s (1 + k s^2) with k < 0 folds at s^2 = -1 / (3 k).
        let g = RadialFactor::polynomial([-0.1, 0.0, 0.0, 0.0]);
        let field = g.valid_field(f64::INFINITY);
        assert!((field.rho - 10.0 / 3.0).abs() < 1e-14);
        let s = field.rho.sqrt();
        assert!((field.distorted_radius - s * (1.0 - 0.1 * field.rho)).abs() < 1e-14);
        // Pincushion never folds; a cap bounds it.
        let g = RadialFactor::polynomial([0.1, 0.01, 0.0, 0.0]);
        assert_eq!(g.valid_field(f64::INFINITY).rho, f64::INFINITY);
        assert_eq!(g.valid_field(9.0).rho, 9.0);
        // A pole of the rational factor: D = 1 - rho / 4 vanishes at rho = 4, where the
        // map still increases (towards infinity).
        let g = RadialFactor::rational([0.0; 3], [-0.25, 0.0, 0.0]);
        let field = g.valid_field(f64::INFINITY);
        assert!((field.rho - 4.0).abs() < 1e-14);
        assert_eq!(field.distorted_radius, f64::INFINITY);
    }

    #[test]
    fn a_rational_fold_matches_a_dense_scan() {
        let g = RadialFactor::rational([-0.12, 0.021, 0.0011], [0.15, 0.031, 0.0023]);
        let field = g.valid_field(f64::INFINITY);
        let f = |s: f64| s * g.value(s * s);
        let fold = (1..400_000)
            .map(|i| i as f64 * 1e-5)
            .find(|&s| f(s + 1e-5) <= f(s))
            .unwrap();
        assert!(
            (field.rho.sqrt() - fold).abs() < 2e-5,
            "{} vs {fold}",
            field.rho.sqrt()
        );
    }
}
