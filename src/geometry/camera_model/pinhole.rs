//! COLMAP's SIMPLE_PINHOLE (`f, cx, cy`) and PINHOLE (`fx, fy, cx, cy`): no distortion, so
//! projection and unprojection are exact (`src/colmap/sensor/models.h`); and the affine part
//! `K` every model ends with.

use nalgebra::Vector2;

use crate::geometry::Intrinsics;

/// Parameter names of SIMPLE_PINHOLE, in COLMAP's order.
pub(super) const SIMPLE_PINHOLE_PARAMS: &[&str] = &["f", "cx", "cy"];
/// Parameter names of PINHOLE, in COLMAP's order.
pub(super) const PINHOLE_PARAMS: &[&str] = &["fx", "fy", "cx", "cy"];

/// `K` of a model with one focal length: params `f, cx, cy, ...`.
pub(super) fn one_focal(params: &[f64]) -> Intrinsics {
    Intrinsics::new(params[0], params[0], params[1], params[2])
}

/// `K` of a model with two focal lengths: params `fx, fy, cx, cy, ...`.
pub(super) fn two_focal(params: &[f64]) -> Intrinsics {
    Intrinsics::new(params[0], params[1], params[2], params[3])
}

/// The pixel `K [m, 1]` of a (distorted) normalised image point `m`.
#[inline]
pub(super) fn img_from_normalized(k: &Intrinsics, m: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(k.fx * m.x + k.skew * m.y + k.cx, k.fy * m.y + k.cy)
}

/// `K^-1` by products: `y = (v - cy) / fy`, `x = (u - cx) / fx - (skew / fx) y`, with the
/// reciprocals computed once (within an ulp or two of the divisions, and no division on
/// the undistortion's critical path).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct InverseK {
    cx: f64,
    cy: f64,
    fx_inv: f64,
    fy_inv: f64,
    skew_over_fx: f64,
}

impl InverseK {
    pub(super) fn new(k: &Intrinsics) -> Self {
        Self {
            cx: k.cx,
            cy: k.cy,
            fx_inv: 1.0 / k.fx,
            fy_inv: 1.0 / k.fy,
            skew_over_fx: k.skew / k.fx,
        }
    }

    /// The normalised image point of a pixel, `K^-1 [u, v, 1]` without its last entry.
    #[inline]
    pub(super) fn normalized_from_img(&self, pixel: &Vector2<f64>) -> Vector2<f64> {
        let y = (pixel.y - self.cy) * self.fy_inv;
        Vector2::new((pixel.x - self.cx) * self.fx_inv - self.skew_over_fx * y, y)
    }
}
