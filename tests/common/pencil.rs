//! Brute-force oracle for two-view triangulation: a dense scan of the pencil of epipolar
//! planes (the planes through the baseline), refined by golden-section search.
//!
//! Every two-view optimal method minimises a cost that depends only on the epipolar plane
//! the corrected point lies on: for a plane, the best point in each image is the foot of the
//! perpendicular from the observation to the epipolar line (pixel costs) or the projection
//! of the observed ray onto the plane (angular costs). Scanning the plane's angle phi over
//! [0, pi) therefore finds the global minimum of such a cost, independently of any closed
//! form.

use nalgebra::{Matrix3, Vector3};
use trilab::triangulation::View;

/// Residuals of both observations against the epipolar plane of angle `phi`.
#[derive(Debug, Clone, Copy)]
pub struct PlaneResiduals {
    /// Pixel distance from each observation to its epipolar line.
    pub pixel: [f64; 2],
    /// Angle (radians) between each observed ray and the plane.
    pub angle: [f64; 2],
}

/// The pencil of epipolar planes of two views, in camera-1 coordinates.
pub struct Pencil {
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    r01: Matrix3<f64>,
    k_inv_t: [Matrix3<f64>; 2],
    pixels: [Vector3<f64>; 2],
    bearings_in_cam1: [Vector3<f64>; 2],
}

impl Pencil {
    pub fn new(views: &[View<'_>]) -> Self {
        let (p0, p1) = (
            views[0].camera.cam_from_world(),
            views[1].camera.cam_from_world(),
        );
        let r01 = p1.rotation * p0.rotation.transpose();
        let t01 = (p1.translation - r01 * p0.translation).normalize();
        let helper = if t01.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = t01.cross(&helper).normalize();
        let e2 = t01.cross(&e1);
        let pixel = |i: usize| Vector3::new(views[i].pixel.x, views[i].pixel.y, 1.0);
        Self {
            e1,
            e2,
            r01,
            k_inv_t: [
                views[0].camera.k_inv().transpose(),
                views[1].camera.k_inv().transpose(),
            ],
            pixels: [pixel(0), pixel(1)],
            bearings_in_cam1: [
                r01 * views[0].camera.bearing_in_cam(&views[0].pixel),
                views[1].camera.bearing_in_cam(&views[1].pixel),
            ],
        }
    }

    /// Unit normal (camera-1 coordinates) of the plane of angle `phi`.
    pub fn normal(&self, phi: f64) -> Vector3<f64> {
        self.e1 * phi.cos() + self.e2 * phi.sin()
    }

    pub fn residuals(&self, phi: f64) -> PlaneResiduals {
        let n_in_cam1 = self.normal(phi);
        let normals = [self.r01.transpose() * n_in_cam1, n_in_cam1];
        let mut pixel = [0.0; 2];
        let mut angle = [0.0; 2];
        for i in 0..2 {
            let line = self.k_inv_t[i] * normals[i];
            pixel[i] = line.dot(&self.pixels[i]).abs() / line.xy().norm();
            angle[i] = n_in_cam1
                .dot(&self.bearings_in_cam1[i])
                .abs()
                .clamp(0.0, 1.0)
                .asin();
        }
        PlaneResiduals { pixel, angle }
    }

    /// Global minimum over the pencil of `cost(residuals(phi))`: a scan of `samples`
    /// angles, then golden-section refinement around the best few local minima.
    pub fn minimum(&self, samples: usize, cost: impl Fn(&PlaneResiduals) -> f64) -> f64 {
        let step = std::f64::consts::PI / samples as f64;
        let values: Vec<f64> = (0..samples)
            .map(|k| cost(&self.residuals(k as f64 * step)))
            .collect();
        let mut best = f64::INFINITY;
        for k in 0..samples {
            let (prev, next) = (
                values[(k + samples - 1) % samples],
                values[(k + 1) % samples],
            );
            if values[k] <= prev && values[k] <= next {
                let phi = k as f64 * step;
                best = best.min(golden(|p| cost(&self.residuals(p)), phi - step, phi + step));
            }
        }
        best
    }
}

fn golden(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() < 1e-15 {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = f(d);
        }
    }
    fc.min(fd)
}
