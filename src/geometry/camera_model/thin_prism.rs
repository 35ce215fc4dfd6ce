//! COLMAP's THIN_PRISM_FISHEYE (`fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1`; Weng et
//! al., "Camera Calibration with Distortion Models and Accuracy Evaluation", TPAMI 1992).
//!
//! The equidistant fisheye point `m` (see `fisheye.rs`, `rho = theta^2`) is distorted as
//! `m_d = (1 + k1 rho + k2 rho^2 + k3 rho^3 + k4 rho^4) m + decentering(p1, p2) + (sx1, sy1) rho`
//! (COLMAP `src/colmap/sensor/models.h`), then `pixel = K m_d`.

use super::opencv::Decentering;
use super::radial::RadialFactor;

/// Parameter names of THIN_PRISM_FISHEYE, in COLMAP's order.
pub(super) const THIN_PRISM_FISHEYE_PARAMS: &[&str] = &[
    "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "sx1", "sy1",
];

/// The radial factor and the non-radial terms of the params after `fx, fy, cx, cy`.
pub(super) fn distortion(extra_params: &[f64]) -> (RadialFactor, Option<Decentering>) {
    let [k1, k2, p1, p2, k3, k4, sx1, sy1] = [0, 1, 2, 3, 4, 5, 6, 7].map(|i| extra_params[i]);
    let radial = RadialFactor::polynomial([k1, k2, k3, k4]);
    // OpenCV's thin prism `s1 rho + s2 rho^2` in x and `s3 rho + s4 rho^2` in y.
    let decentering = Decentering::new(p1, p2, [sx1, 0.0, sy1, 0.0]);
    (radial, decentering)
}
