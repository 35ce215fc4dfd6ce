//! A lens distortion `m_d = g(|m|^2) m + decentering(m)` of ideal image points and its
//! inverse.
//!
//! # Undistortion
//! - Purely radial distortions (every model without `p`, `s` terms) reduce to one unknown,
//!   the ideal radius `s` with `s g(s^2) = |m_d|`: a Newton iteration safeguarded by
//!   bisection on the valid field, where `s g(s^2)` increases, so it converges for every
//!   pixel the field reaches and fails cleanly for the others.
//! - With decentering or thin prism terms: Newton's method on the 2x2 Jacobian (COLMAP's
//!   `IterativeUndistortion` in `src/colmap/sensor/models.h`, with its trust region), from
//!   the radial fixed-point start `m_d / g(|m_d|^2)`, stopped once a step is below 1e-9 of
//!   the radius (the next error is then of order 1e-18, quadratic convergence) instead of
//!   COLMAP's 1e-5, which leaves about 1e-8 px. A solution where the Jacobian does not keep
//!   orientation, or beyond the radial fold, is rejected: it is a preimage on a folded
//!   sheet, not the lens's ray.
//!
//! The caller checks the round trip in pixels.

use nalgebra::{Matrix2, Vector2};

use super::error::UndistortionError;
use super::opencv::Decentering;
use super::radial::{RadialFactor, ValidField};

/// Relative size of the last Newton step at convergence.
const STEP_TOLERANCE: f64 = 1e-9;
/// Iteration limits (the safeguarded 1D search halves its bracket at worst).
const MAX_RADIAL_ITERATIONS: usize = 200;
const MAX_NEWTON_ITERATIONS: usize = 50;
/// COLMAP's trust region: a step is at most `max(0.1 |m|, 0.1)` long.
const TRUST_RADIUS: f64 = 0.1;

/// A distortion: the radial factor and the optional non-radial terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lens {
    radial: RadialFactor,
    decentering: Option<Decentering>,
}

impl Lens {
    /// `None` for the identity (no distortion at all).
    pub(super) fn new(radial: RadialFactor, decentering: Option<Decentering>) -> Option<Self> {
        let identity = radial == RadialFactor::polynomial([0.0; 4]) && decentering.is_none();
        (!identity).then_some(Self {
            radial,
            decentering,
        })
    }

    /// The distorted point `m_d` of an ideal point `m`.
    #[inline]
    pub(super) fn distort(&self, m: &Vector2<f64>) -> Vector2<f64> {
        let rho = m.norm_squared();
        let radially = m * self.radial.value(rho);
        match &self.decentering {
            None => radially,
            Some(d) => radially + d.offset(m, rho),
        }
    }

    /// `m_d` and `d m_d / d m`.
    #[inline]
    pub(super) fn distort_with_jacobian(&self, m: &Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let rho = m.norm_squared();
        let (g, slope) = self.radial.value_and_slope(rho);
        // d(g(rho) m) / dm = g I + 2 g'(rho) m m^T.
        let two_slope = 2.0 * slope;
        let xy = two_slope * m.x * m.y;
        let radial_jacobian =
            Matrix2::new(g + two_slope * m.x * m.x, xy, xy, g + two_slope * m.y * m.y);
        let radially = m * g;
        match &self.decentering {
            None => (radially, radial_jacobian),
            Some(d) => {
                let (offset, jacobian) = d.offset_and_jacobian(m, rho);
                (radially + offset, radial_jacobian + jacobian)
            }
        }
    }

    /// The ideal point `m` in the valid field with `distort(m) = m_d`.
    ///
    /// # Errors
    /// [`UndistortionError::OutsideValidField`] where no ray of the field reaches `m_d`
    /// (radial models), [`UndistortionError::NotConverged`] or
    /// [`UndistortionError::Fold`] (decentering models).
    pub(super) fn undistort(
        &self,
        m_d: &Vector2<f64>,
        field: &ValidField,
    ) -> Result<Vector2<f64>, UndistortionError> {
        if self.decentering.is_none() {
            let r_d = m_d.norm();
            if r_d == 0.0 {
                return Ok(*m_d);
            }
            let s = self.undistort_radius(r_d, field)?;
            Ok(m_d * (s / r_d))
        } else {
            self.undistort_newton(m_d, field)
        }
    }

    /// The radius `s` in the valid field with `s g(s^2) = r_d > 0`.
    fn undistort_radius(&self, r_d: f64, field: &ValidField) -> Result<f64, UndistortionError> {
        if !(r_d < field.distorted_radius) {
            return Err(UndistortionError::OutsideValidField {
                distorted_radius: r_d,
                max_distorted_radius: field.distorted_radius,
            });
        }
        let residual_and_slope = |s: f64| {
            let rho = s * s;
            let (g, slope) = self.radial.value_and_slope(rho);
            (s * g - r_d, g + 2.0 * rho * slope)
        };
        // Bracket [lo, hi] with s g(s^2) - r_d < 0 at lo and >= 0 at hi.
        let (mut lo, mut hi) = (0.0, field.rho.sqrt());
        if !hi.is_finite() {
            hi = r_d.max(1.0);
            while residual_and_slope(hi).0 < 0.0 {
                lo = hi;
                hi *= 2.0;
                if hi > 1e150 {
                    return Err(UndistortionError::OutsideValidField {
                        distorted_radius: r_d,
                        max_distorted_radius: field.distorted_radius,
                    });
                }
            }
        }
        // The radial fixed-point start r_d / g(r_d^2), or the bracket's midpoint.
        let mut s = r_d / self.radial.value(r_d * r_d);
        if !(s > lo && s < hi) {
            s = 0.5 * (lo + hi);
        }
        for _ in 0..MAX_RADIAL_ITERATIONS {
            let (residual, slope) = residual_and_slope(s);
            if residual == 0.0 {
                return Ok(s);
            }
            if residual < 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            let newton = s - residual / slope;
            if newton > lo && newton < hi {
                let step = (newton - s).abs();
                s = newton;
                if step <= STEP_TOLERANCE * s {
                    return Ok(s);
                }
            } else {
                s = 0.5 * (lo + hi);
                if hi - lo <= 4.0 * f64::EPSILON * hi {
                    return Ok(s);
                }
            }
        }
        Err(UndistortionError::NotConverged {
            iterations: MAX_RADIAL_ITERATIONS,
        })
    }

    /// Newton's method on the 2x2 Jacobian, with COLMAP's trust region.
    fn undistort_newton(
        &self,
        m_d: &Vector2<f64>,
        field: &ValidField,
    ) -> Result<Vector2<f64>, UndistortionError> {
        let g = self.radial.value(m_d.norm_squared());
        let mut m = if g > 0.0 && g.is_finite() {
            m_d / g
        } else {
            *m_d
        };
        for _ in 0..MAX_NEWTON_ITERATIONS {
            let (distorted, jacobian) = self.distort_with_jacobian(&m);
            let residual = distorted - m_d;
            let det = jacobian.m11 * jacobian.m22 - jacobian.m12 * jacobian.m21;
            if !(det > 0.0) {
                return Err(UndistortionError::Fold);
            }
            let mut step = Vector2::new(
                jacobian.m22 * residual.x - jacobian.m12 * residual.y,
                jacobian.m11 * residual.y - jacobian.m21 * residual.x,
            ) / det;
            let radius_squared = (TRUST_RADIUS * TRUST_RADIUS) * m.norm_squared().max(1.0);
            let step_squared = step.norm_squared();
            if step_squared > radius_squared {
                step *= (radius_squared / step_squared).sqrt();
            }
            m -= step;
            let size = m.norm_squared().max(1e-300);
            if step.norm_squared() <= STEP_TOLERANCE * STEP_TOLERANCE * size {
                if !(m.norm_squared() < field.rho) {
                    return Err(UndistortionError::Fold);
                }
                return Ok(m);
            }
        }
        Err(UndistortionError::NotConverged {
            iterations: MAX_NEWTON_ITERATIONS,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::camera_model::opencv;

    #[test]
    fn the_jacobian_matches_finite_differences() {
        let (radial, decentering) = opencv::distortion(&[
            0.217, 0.0105, 0.00098, -0.00071, 0.0011, 0.5, 0.06, 0.004, 0.0012, -0.0004, -0.0009,
            0.0003,
        ]);
        let lens = Lens::new(radial, decentering).unwrap();
        let m = Vector2::new(0.62, -0.35);
        let (_, jacobian) = lens.distort_with_jacobian(&m);
        let h = 1e-6;
        for j in 0..2 {
            let mut e = Vector2::zeros();
            e[j] = h;
            let numeric = (lens.distort(&(m + e)) - lens.distort(&(m - e))) / (2.0 * h);
            assert!((jacobian.column(j) - numeric).norm() < 1e-9, "column {j}");
        }
    }

    #[test]
    fn radial_and_newton_undistortion_agree_on_a_radial_lens() {
        let (radial, _) = opencv::distortion(&[-0.283, 0.092, 0.0, 0.0]);
        let field = radial.valid_field(f64::INFINITY);
        let radial_only = Lens::new(radial, None).unwrap();
        // A decentering too small to matter forces the 2D path.
        let tiny = Decentering::new(1e-300, 0.0, [0.0; 4]);
        let newton = Lens::new(radial, tiny).unwrap();
        for m_d in [
            Vector2::new(0.7, -0.4),
            Vector2::new(1e-9, 2e-9),
            Vector2::new(-0.1, 0.0),
        ] {
            let a = radial_only.undistort(&m_d, &field).unwrap();
            let b = newton.undistort(&m_d, &field).unwrap();
            assert!((a - b).norm() <= 1e-15 * (1.0 + a.norm()), "{a} vs {b}");
            assert!((radial_only.distort(&a) - m_d).norm() < 1e-15);
        }
    }
}
