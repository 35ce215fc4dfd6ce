//! OpenCV's distortion model: COLMAP's OPENCV (`fx, fy, cx, cy, k1, k2, p1, p2`) and
//! FULL_OPENCV (`fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6`), and OpenCV's own
//! `distortion` vector `k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]` (the rational model and
//! thin prism terms of OpenCV's calib3d documentation; the tilt terms `tau` are not taken).
//!
//! With `m = (x, y)` the normalised image point and `r^2 = x^2 + y^2`:
//! `x_d = x g + 2 p1 x y + p2 (r^2 + 2 x^2) + s1 r^2 + s2 r^4`,
//! `y_d = y g + p1 (r^2 + 2 y^2) + 2 p2 x y + s3 r^2 + s4 r^4`,
//! `g = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)`, then `pixel = K m_d`.

use nalgebra::{Matrix2, Vector2};

use super::radial::RadialFactor;

/// Parameter names of OPENCV, in COLMAP's order.
pub(super) const OPENCV_PARAMS: &[&str] = &["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"];
/// Parameter names of FULL_OPENCV, in COLMAP's order.
pub(super) const FULL_OPENCV_PARAMS: &[&str] = &[
    "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6",
];
/// The lengths OpenCV accepts for the distortion vector (14, with the tilt, is not taken).
pub(super) const DISTORTION_LENGTHS: [usize; 4] = [4, 5, 8, 12];

/// The non-radial terms: decentering `p1, p2` and thin prism `s1..s4` (OpenCV's names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Decentering {
    p1: f64,
    p2: f64,
    s: [f64; 4],
    /// Any thin prism term is non-zero (OPENCV and FULL_OPENCV have none).
    prism: bool,
}

impl Decentering {
    /// `None` when every term is zero (the distortion is then purely radial).
    pub(super) fn new(p1: f64, p2: f64, s: [f64; 4]) -> Option<Self> {
        let prism = s != [0.0; 4];
        (p1 != 0.0 || p2 != 0.0 || prism).then_some(Self { p1, p2, s, prism })
    }

    /// The offset added to the radially distorted point `g m`, at `rho = |m|^2`.
    #[inline]
    pub(super) fn offset(&self, m: &Vector2<f64>, rho: f64) -> Vector2<f64> {
        let (x, y) = (m.x, m.y);
        let xy2 = 2.0 * x * y;
        let decentering = Vector2::new(
            self.p1 * xy2 + self.p2 * (rho + 2.0 * x * x),
            self.p1 * (rho + 2.0 * y * y) + self.p2 * xy2,
        );
        if self.prism {
            let [s1, s2, s3, s4] = self.s;
            decentering + Vector2::new(rho * (s1 + s2 * rho), rho * (s3 + s4 * rho))
        } else {
            decentering
        }
    }

    /// The offset and its Jacobian with respect to `m`.
    #[inline]
    pub(super) fn offset_and_jacobian(
        &self,
        m: &Vector2<f64>,
        rho: f64,
    ) -> (Vector2<f64>, Matrix2<f64>) {
        let (x, y, p1, p2) = (m.x, m.y, self.p1, self.p2);
        let cross = 2.0 * (p1 * x + p2 * y);
        let mut jacobian = Matrix2::new(
            2.0 * p1 * y + 6.0 * p2 * x,
            cross,
            cross,
            6.0 * p1 * y + 2.0 * p2 * x,
        );
        if self.prism {
            let [s1, s2, s3, s4] = self.s;
            // d(s1 rho + s2 rho^2) / d(x, y) = 2 (s1 + 2 s2 rho) (x, y), likewise s3, s4.
            let prism_x = 2.0 * (s1 + 2.0 * s2 * rho);
            let prism_y = 2.0 * (s3 + 2.0 * s4 * rho);
            jacobian += Matrix2::new(prism_x * x, prism_x * y, prism_y * x, prism_y * y);
        }
        (self.offset(m, rho), jacobian)
    }
}

/// The radial factor and decentering of OpenCV's coefficients `k1 k2 p1 p2 [k3 [k4 k5 k6
/// [s1 s2 s3 s4]]]` (any length up to 12; missing ones are zero). OPENCV's and
/// FULL_OPENCV's params after `fx, fy, cx, cy` are in this order.
pub(super) fn distortion(coefficients: &[f64]) -> (RadialFactor, Option<Decentering>) {
    let c = |i: usize| coefficients.get(i).copied().unwrap_or(0.0);
    let radial = RadialFactor::rational([c(0), c(1), c(4)], [c(5), c(6), c(7)]);
    let decentering = Decentering::new(c(2), c(3), [c(8), c(9), c(10), c(11)]);
    (radial, decentering)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jacobian_matches_finite_differences() {
        let d = Decentering::new(0.0012, -0.0008, [0.0012, -0.0004, -0.0009, 0.0003]).unwrap();
        let m = Vector2::new(0.41, -0.27);
        let (_, jacobian) = d.offset_and_jacobian(&m, m.norm_squared());
        let h = 1e-6;
        for j in 0..2 {
            let mut e = Vector2::zeros();
            e[j] = h;
            let (a, b) = (m + e, m - e);
            let numeric =
                (d.offset(&a, a.norm_squared()) - d.offset(&b, b.norm_squared())) / (2.0 * h);
            assert!((jacobian.column(j) - numeric).norm() < 1e-10, "column {j}");
        }
        assert!(Decentering::new(0.0, 0.0, [0.0; 4]).is_none());
    }
}
