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
        let n = self.numerator_value(rho, rho * rho);
        if self.rational {
            // n * (1 / d), as in `value_and_slope`, so both round alike.
            n * (1.0 / self.denominator_value(rho, rho * rho))
        } else {
            n
        }
    }

    /// `(g(rho), dg / drho)`.
    #[inline]
    pub(super) fn value_and_slope(&self, rho: f64) -> (f64, f64) {
        let [n1, n2, n3, n4] = self.numerator;
        let rho2 = rho * rho;
        let n = self.numerator_value(rho, rho2);
        // Estrin's scheme (pairs of terms in parallel): the chain of dependent operations
        // is what an undistortion's Newton iteration waits on.
        let dn = (n1 + 2.0 * n2 * rho) + rho2 * (3.0 * n3 + 4.0 * n4 * rho);
        if self.rational {
            let [d1, d2, d3] = self.denominator;
            let d = self.denominator_value(rho, rho2);
            let dd = (d1 + 2.0 * d2 * rho) + 3.0 * d3 * rho2;
            let inv = 1.0 / d;
            let g = n * inv;
            (g, (dn - g * dd) * inv)
        } else {
            (n, dn)
        }
    }

    /// `N(rho)` by Estrin's scheme, given `rho^2`.
    #[inline]
    fn numerator_value(&self, rho: f64, rho2: f64) -> f64 {
        let [n1, n2, n3, n4] = self.numerator;
        (1.0 + n1 * rho) + rho2 * ((n2 + n3 * rho) + n4 * rho2)
    }

    /// `D(rho)` by Estrin's scheme, given `rho^2`.
    #[inline]
    fn denominator_value(&self, rho: f64, rho2: f64) -> f64 {
        let [d1, d2, d3] = self.denominator;
        (1.0 + d1 * rho) + rho2 * (d2 + d3 * rho)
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

/// Intervals of [`RadialInverse`]'s table.
const INVERSE_INTERVALS: usize = 32;

/// A cubic Hermite table of the inverse radial map as a scale: `q(r_d^2) = s / r_d` with
/// `s g(s^2) = r_d`, on `r_d^2` in `[0, max^2]`. The undistortion's start is then
/// `m = q(|m_d|^2) m_d`, without a square root or a division; within about 1e-6 of the root
/// over the image for the fixtures' lenses, so that two Newton steps reach rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RadialInverse {
    /// `1 / h`, `h` the node spacing in `r_d^2`.
    inverse_spacing: f64,
    /// `q` at the nodes `r_d^2 = i h`.
    scale: [f64; INVERSE_INTERVALS + 1],
    /// `h dq / d(r_d^2)` at the nodes.
    scaled_slope: [f64; INVERSE_INTERVALS + 1],
    /// The index of the last node solved (the table covers `[0, end h]`; 0: empty).
    end: f64,
}

impl RadialInverse {
    /// The table of `radial` for distorted radii up to `max_distorted_radius`, cut short of
    /// the fold.
    pub(super) fn new(
        radial: &RadialFactor,
        field: &ValidField,
        max_distorted_radius: f64,
    ) -> Self {
        let mut table = Self {
            inverse_spacing: 0.0,
            scale: [0.0; INVERSE_INTERVALS + 1],
            scaled_slope: [0.0; INVERSE_INTERVALS + 1],
            end: 0.0,
        };
        let max = max_distorted_radius.min(field.distorted_radius * (1.0 - 1e-6));
        if !(max > 0.0 && max.is_finite()) {
            return table;
        }
        let h = max * max / INVERSE_INTERVALS as f64;
        table.inverse_spacing = 1.0 / h;
        let s_max = field.rho.sqrt();
        // At r_d = 0: q = 1 and dq / d(r_d^2) = -g'(0) (s = r_d (1 - g'(0) r_d^2 + ...)).
        table.scale[0] = 1.0;
        table.scaled_slope[0] = -h * radial.value_and_slope(0.0).1;
        let mut s: f64 = 0.0;
        let mut ds_dr: f64 = 1.0;
        let mut r_previous: f64 = 0.0;
        for i in 1..=INVERSE_INTERVALS {
            let r_d = (i as f64 * h).sqrt();
            // Newton from the previous node's tangent; the map increases on [0, s_max).
            s += (r_d - r_previous) * ds_dr;
            r_previous = r_d;
            let mut converged = false;
            for _ in 0..50 {
                let rho = s * s;
                let (g, dg) = radial.value_and_slope(rho);
                let step = (s * g - r_d) / (g + 2.0 * rho * dg);
                s -= step;
                if step.abs() <= 1e-14 * s.abs() {
                    converged = true;
                    break;
                }
            }
            let rho = s * s;
            let (g, dg) = radial.value_and_slope(rho);
            ds_dr = 1.0 / (g + 2.0 * rho * dg);
            if !(converged && s > 0.0 && s < s_max && ds_dr > 0.0 && ds_dr.is_finite()) {
                break;
            }
            // q = s / r_d, dq / d(r_d^2) = (r_d ds/dr_d - s) / (2 r_d^3).
            table.scale[i] = s / r_d;
            table.scaled_slope[i] = h * (r_d * ds_dr - s) / (2.0 * r_d * r_d * r_d);
            table.end = i as f64;
        }
        table
    }

    /// The interpolated scale `q(r_d^2)` and its slope `dq / d(r_d^2)`, `None` beyond the
    /// table.
    #[inline(always)]
    pub(super) fn scale_and_slope(&self, r_d_squared: f64) -> Option<(f64, f64)> {
        let x = r_d_squared * self.inverse_spacing;
        // Also false for NaN; then `x` is in [0, 32) and converts exactly (a 32-bit
        // conversion is a few instructions, a saturating f64 -> usize about thirty).
        if !(x < self.end) {
            return None;
        }
        let i = x as u32 as usize;
        let t = x - i as f64;
        let u = 1.0 - t;
        let (q0, m0, q1, m1) = (
            self.scale[i],
            self.scaled_slope[i],
            self.scale[i + 1],
            self.scaled_slope[i + 1],
        );
        // Hermite basis (1 + 2t) u^2, t u^2, t^2 (3 - 2t), -t^2 u and its derivative.
        let (tt, uu, tu) = (t * t, u * u, t * u);
        let q =
            ((1.0 + 2.0 * t) * uu * q0 + t * uu * m0) + (tt * (3.0 - 2.0 * t) * q1 - tt * u * m1);
        let dq_dt = 6.0 * tu * (q1 - q0) + (u * (1.0 - 3.0 * t) * m0 - t * (2.0 - 3.0 * t) * m1);
        Some((q, dq_dt * self.inverse_spacing))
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
    fn the_inverse_table_starts_close_to_the_root() {
        for g in [
            RadialFactor::polynomial([-0.283, 0.092, 0.0, 0.0]),
            RadialFactor::polynomial([0.062, -0.0148, 0.0021, -0.00041]),
            RadialFactor::rational([0.217, 0.0105, 0.0011], [0.5, 0.06, 0.004]),
            RadialFactor::polynomial([-0.4, 0.0, 0.0, 0.0]),
        ] {
            let field = g.valid_field(f64::INFINITY);
            let table = RadialInverse::new(&g, &field, 1.2);
            assert!(table.end > 0.0);
            let covered = table.end / table.inverse_spacing;
            let mut worst: f64 = 0.0;
            for k in 1..1000 {
                let s = 3.0 * k as f64 / 1000.0;
                if s * s >= field.rho {
                    break;
                }
                let (value, slope) = g.value_and_slope(s * s);
                let r_d = s * value;
                match table.scale_and_slope(r_d * r_d).map(|(q, _)| q) {
                    // Where the map is not flat (a lens's image, not the folding margin).
                    Some(q) if value + 2.0 * s * s * slope > 0.25 => {
                        worst = worst.max((q * r_d - s).abs());
                    }
                    Some(_) => {}
                    None => assert!(
                        r_d * r_d >= covered * (1.0 - 1e-12),
                        "{r_d} within {covered}"
                    ),
                }
            }
            // 3.5e-7 for the OPENCV lens, 4.5e-10 for the fisheye; 1.0e-5 in the rational
            // lens's flat margin beyond its image and 4.4e-5 next to the k = -0.4 fold.
            assert!(worst < 1e-4, "{g:?}: {worst:e}");
        }
        let g = RadialFactor::polynomial([0.1, 0.0, 0.0, 0.0]);
        let empty = RadialInverse::new(&g, &g.valid_field(f64::INFINITY), f64::NAN);
        assert_eq!(empty.scale_and_slope(0.25), None);
    }

    #[test]
    fn the_inverse_table_slope_is_the_derivative_of_its_scale() {
        let g = RadialFactor::polynomial([-0.283, 0.092, 0.0, 0.0]);
        let table = RadialInverse::new(&g, &g.valid_field(f64::INFINITY), 1.2);
        for rho in [0.01, 0.2, 0.7777, 1.3] {
            let h = 1e-7;
            let (_, slope) = table.scale_and_slope(rho).unwrap();
            let numeric = (table.scale_and_slope(rho + h).unwrap().0
                - table.scale_and_slope(rho - h).unwrap().0)
                / (2.0 * h);
            assert!(
                (slope - numeric).abs() < 1e-7,
                "{rho}: {slope} vs {numeric}"
            );
        }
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
