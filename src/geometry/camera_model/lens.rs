//! A lens distortion `m_d = g(|m|^2) m + decentering(m)` of ideal image points and its
//! inverse.
//!
//! # Undistortion
//! - Purely radial distortions (every model without `p`, `s` terms) reduce to one unknown,
//!   the ideal radius `s` with `s g(s^2) = |m_d|`: a Newton iteration safeguarded by
//!   bisection on the valid field, where `s g(s^2)` increases, so it converges for every
//!   pixel the field reaches and fails cleanly for the others. It starts from a cubic
//!   Hermite table of the inverse ([`RadialInverse`], built with the model), within about
//!   1e-6 over the image, so two Newton steps reach rounding.
//! - With decentering or thin prism terms: Newton's method on the 2x2 Jacobian (COLMAP's
//!   `IterativeUndistortion` in `src/colmap/sensor/models.h`, with its trust region), from
//!   the radial inverse of `m_d` and two fixed-point steps on the small non-radial terms
//!   (`m = R^-1(m_d - decentering(m))`); a Newton step and a chord step (the same
//!   Jacobian) then reach rounding.
//!   A solution where the Jacobian does not keep orientation, or beyond the radial fold,
//!   is rejected: it is a preimage on a folded-over sheet, not the lens's ray.
//!
//! Both stop after a Newton step `delta` below 1e-8 of the radius: the error left is then
//! about `C delta^2` with `C = |f''| / (2 |f'|)` the curvature ratio of the map (of order 1
//! inside a lens's field), about 1e-16; COLMAP stops at steps of 1e-5, which leaves about
//! 1e-8 px. The caller checks the round trip in pixels.

use nalgebra::{Matrix2, Vector2};

use super::error::UndistortionError;
use super::opencv::Decentering;
use super::radial::{RadialFactor, RadialInverse, ValidField};

/// Relative size of the last Newton step at convergence.
const STEP_TOLERANCE: f64 = 1e-8;
/// Iteration limits (the safeguarded 1D search halves its bracket at worst).
const MAX_RADIAL_ITERATIONS: usize = 200;
const MAX_NEWTON_ITERATIONS: usize = 50;
/// COLMAP's trust region: a step is at most `max(0.1 |m|, 0.1)` long.
const TRUST_RADIUS: f64 = 0.1;

/// A distortion: the radial factor, the optional non-radial terms, the table of the radial
/// inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lens {
    radial: RadialFactor,
    decentering: Option<Decentering>,
    inverse: RadialInverse,
}

impl Lens {
    /// `None` for the identity (no distortion at all). The inverse table covers distorted
    /// radii up to `max_distorted_radius` (the image's corners and a margin).
    pub(super) fn new(
        radial: RadialFactor,
        decentering: Option<Decentering>,
        field: &ValidField,
        max_distorted_radius: f64,
    ) -> Option<Self> {
        let identity = radial == RadialFactor::polynomial([0.0; 4]) && decentering.is_none();
        (!identity).then(|| Self {
            radial,
            decentering,
            inverse: RadialInverse::new(&radial, field, max_distorted_radius),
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
    #[inline(always)]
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
        match &self.decentering {
            None => {
                let r_d = m_d.norm();
                if r_d == 0.0 {
                    return Ok(*m_d);
                }
                // Off the iteration's critical path: only the product waits for `s`.
                let inverse_r_d = 1.0 / r_d;
                let s = self.undistort_radius(r_d, field)?;
                Ok(m_d * (s * inverse_r_d))
            }
            Some(decentering) => self.undistort_newton(m_d, decentering, field),
        }
    }

    /// The start of the radial inverse as a scale of the distorted point: the table, else
    /// the fixed-point step `1 / g(r_d^2)`.
    #[inline]
    fn radial_start_scale(&self, r_d_squared: f64) -> f64 {
        match self.inverse.scale_and_slope(r_d_squared) {
            Some((q, _)) => q,
            None => 1.0 / self.radial.value(r_d_squared),
        }
    }

    /// The start of Newton's method with non-radial terms `t`: the radial inverse `m0` of
    /// `m_d`, then two fixed-point steps `m_(k+1) = q(|c_k|^2) c_k`, `c_k = m_d - t(m_k)`
    /// (the terms are small, each step shrinks the error by about `|dt / dm|`), with
    /// `q(|c_k|^2)` extrapolated from the table's slope at `|m_d|^2`.
    #[inline(always)]
    fn decentered_start(&self, m_d: &Vector2<f64>, decentering: &Decentering) -> Vector2<f64> {
        let rho_d = m_d.norm_squared();
        let Some((q, slope)) = self.inverse.scale_and_slope(rho_d) else {
            let m0 = m_d * self.radial_start_scale(rho_d);
            let corrected = m_d - decentering.offset(&m0, m0.norm_squared());
            return corrected * self.radial_start_scale(corrected.norm_squared());
        };
        let step = |m: &Vector2<f64>| {
            let corrected = m_d - decentering.offset(m, m.norm_squared());
            corrected * (q + slope * (corrected.norm_squared() - rho_d))
        };
        step(&step(&(m_d * q)))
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
        // [lo, hi] brackets the root: s g(s^2) - r_d < 0 at lo and > 0 at hi. Without a
        // fold hi stays infinite until a residual turns positive.
        let (mut lo, mut hi) = (0.0, field.rho.sqrt());
        let mut s = r_d * self.radial_start_scale(r_d * r_d);
        if !(s > lo && s < hi) {
            s = if hi.is_finite() { 0.5 * (lo + hi) } else { r_d };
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
            } else if hi.is_finite() {
                s = 0.5 * (lo + hi);
                if hi - lo <= 4.0 * f64::EPSILON * hi {
                    return Ok(s);
                }
            } else {
                // Not bracketed and Newton fails (a vanishing slope): move outwards.
                s = 2.0 * s.max(lo);
                if s > 1e150 {
                    break;
                }
            }
        }
        Err(UndistortionError::NotConverged {
            iterations: MAX_RADIAL_ITERATIONS,
        })
    }

    /// Newton's method on the 2x2 Jacobian, with COLMAP's trust region.
    ///
    /// The second step reuses the first step's Jacobian (a chord step, no new Jacobian or
    /// division); after steps `d1`, `d2` its error is about `C |d1| |d2|` (the chord's
    /// contraction is `C |d1|`), kept when `|d1| |d2|` is below `STEP_TOLERANCE^2 |m|^2`,
    /// as after a Newton step of `STEP_TOLERANCE`. Otherwise full Newton steps follow.
    fn undistort_newton(
        &self,
        m_d: &Vector2<f64>,
        decentering: &Decentering,
        field: &ValidField,
    ) -> Result<Vector2<f64>, UndistortionError> {
        let mut m = self.decentered_start(m_d, decentering);
        if !(m.x.is_finite() && m.y.is_finite()) {
            m = *m_d;
        }
        let (first, inverse_jacobian) = self.newton_step(&m, m_d)?;
        let size = m.norm_squared();
        let first_squared = first.norm_squared();
        if first_squared > (TRUST_RADIUS * TRUST_RADIUS) * size.max(1.0) {
            return self.undistort_damped(m, m_d, field, 0);
        }
        m -= first;
        let tolerance_squared = STEP_TOLERANCE * STEP_TOLERANCE * m.norm_squared().max(1e-300);
        if first_squared <= tolerance_squared {
            return self.accept(m, field);
        }
        let chord = inverse_jacobian * (self.distort(&m) - m_d);
        let chord_squared = chord.norm_squared();
        if first_squared * chord_squared <= tolerance_squared * tolerance_squared {
            return self.accept(m - chord, field);
        }
        for _ in 1..MAX_NEWTON_ITERATIONS {
            let (step, _) = self.newton_step(&m, m_d)?;
            let size = m.norm_squared();
            let step_squared = step.norm_squared();
            if step_squared > (TRUST_RADIUS * TRUST_RADIUS) * size.max(1.0) {
                return self.undistort_damped(m, m_d, field, 1);
            }
            m -= step;
            if step_squared <= STEP_TOLERANCE * STEP_TOLERANCE * size.max(1e-300) {
                return self.accept(m, field);
            }
        }
        Err(UndistortionError::NotConverged {
            iterations: MAX_NEWTON_ITERATIONS,
        })
    }

    /// [`Lens::undistort_newton`] from `m` on, each step cut to COLMAP's trust region
    /// `max(0.1 |m|, 0.1)`.
    #[cold]
    #[inline(never)]
    fn undistort_damped(
        &self,
        mut m: Vector2<f64>,
        m_d: &Vector2<f64>,
        field: &ValidField,
        done: usize,
    ) -> Result<Vector2<f64>, UndistortionError> {
        for _ in done..MAX_NEWTON_ITERATIONS {
            let (mut step, _) = self.newton_step(&m, m_d)?;
            let size = m.norm_squared();
            let radius_squared = (TRUST_RADIUS * TRUST_RADIUS) * size.max(1.0);
            let step_squared = step.norm_squared();
            if step_squared > radius_squared {
                step *= (radius_squared / step_squared).sqrt();
            }
            m -= step;
            if step.norm_squared() <= STEP_TOLERANCE * STEP_TOLERANCE * size.max(1e-300) {
                return self.accept(m, field);
            }
        }
        Err(UndistortionError::NotConverged {
            iterations: MAX_NEWTON_ITERATIONS,
        })
    }

    /// The Newton step `J^-1 (distort(m) - m_d)` and `J^-1`, or [`UndistortionError::Fold`]
    /// where the Jacobian does not keep orientation.
    #[inline(always)]
    fn newton_step(
        &self,
        m: &Vector2<f64>,
        m_d: &Vector2<f64>,
    ) -> Result<(Vector2<f64>, Matrix2<f64>), UndistortionError> {
        let (distorted, jacobian) = self.distort_with_jacobian(m);
        let residual = distorted - m_d;
        let det = jacobian.m11 * jacobian.m22 - jacobian.m12 * jacobian.m21;
        if !(det > 0.0) {
            return Err(UndistortionError::Fold);
        }
        let inverse_det = 1.0 / det;
        let inverse = Matrix2::new(
            jacobian.m22 * inverse_det,
            -jacobian.m12 * inverse_det,
            -jacobian.m21 * inverse_det,
            jacobian.m11 * inverse_det,
        );
        Ok((inverse * residual, inverse))
    }

    /// A converged `m`, unless it lies beyond the radial fold.
    #[inline(always)]
    fn accept(
        &self,
        m: Vector2<f64>,
        field: &ValidField,
    ) -> Result<Vector2<f64>, UndistortionError> {
        if m.norm_squared() < field.rho {
            Ok(m)
        } else {
            Err(UndistortionError::Fold)
        }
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
        let field = radial.valid_field(f64::INFINITY);
        let lens = Lens::new(radial, decentering, &field, 1.0).unwrap();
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
        let radial_only = Lens::new(radial, None, &field, 1.0).unwrap();
        // A decentering too small to matter forces the 2D path.
        let tiny = Decentering::new(1e-300, 0.0, [0.0; 4]);
        let newton = Lens::new(radial, tiny, &field, 1.0).unwrap();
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
