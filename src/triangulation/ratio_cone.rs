use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

use super::View;

/// One view's error as the ratio `|N Y + n| / (e . Y + d)` of an affine 2-vector's norm
/// to an affine depth, in coordinates `Y = X - origin` (`origin` fixed when built).
///
/// Pixel reprojection error: the rows of `K R` less the observed pixel times the third
/// row. Tangent of the angular error: the observed unit ray `m` and two unit vectors
/// orthogonal to it, applied to the point in camera coordinates. Each is quasi-convex in
/// front of the camera (`e . Y + d > 0`), its sublevel sets second-order cones.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RatioCone {
    pub numerator: Matrix2x3<f64>,
    pub numerator_at_origin: Vector2<f64>,
    pub depth: Vector3<f64>,
    pub depth_at_origin: f64,
}

/// The ratio with its gradient and Hessian at a point in front of the camera.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SecondOrder {
    pub value: f64,
    pub gradient: Vector3<f64>,
    pub hessian: Matrix3<f64>,
}

impl RatioCone {
    /// The pixel reprojection error `|pi(K (R X + t)) - u|`.
    pub fn reprojection(view: &View<'_>, origin: &Vector3<f64>) -> Self {
        let k = view.camera.intrinsics().matrix();
        let rotation = view.camera.cam_from_world().rotation;
        let kr = k * rotation;
        let at_origin = k * view.camera.point_in_cam(origin);
        let (u, v) = (view.pixel.x, view.pixel.y);
        let row = |i: usize, c: f64| kr.row(i) - kr.row(2) * c;
        Self {
            numerator: Matrix2x3::from_rows(&[row(0, u), row(1, v)]),
            numerator_at_origin: Vector2::new(
                at_origin.x - u * at_origin.z,
                at_origin.y - v * at_origin.z,
            ),
            depth: kr.row(2).transpose(),
            depth_at_origin: at_origin.z,
        }
    }

    /// The tangent of the angle between the observed ray and the ray to the point.
    pub fn angular(view: &View<'_>, origin: &Vector3<f64>) -> Self {
        let m = view.camera.bearing_in_cam(&view.pixel).normalize();
        let helper = if m.x.abs() < 0.6 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let first = m.cross(&helper).normalize();
        let second = m.cross(&first);
        let rotation = view.camera.cam_from_world().rotation;
        let at_origin = view.camera.point_in_cam(origin);
        let row = |axis: &Vector3<f64>| axis.transpose() * rotation;
        Self {
            numerator: Matrix2x3::from_rows(&[row(&first), row(&second)]),
            numerator_at_origin: Vector2::new(first.dot(&at_origin), second.dot(&at_origin)),
            depth: row(&m).transpose(),
            depth_at_origin: m.dot(&at_origin),
        }
    }

    pub fn depth_at(&self, y: &Vector3<f64>) -> f64 {
        self.depth.dot(y) + self.depth_at_origin
    }

    /// The ratio; infinite where the depth is not positive.
    pub fn value(&self, y: &Vector3<f64>) -> f64 {
        let depth = self.depth_at(y);
        if depth > 0.0 {
            (self.numerator * y + self.numerator_at_origin).norm() / depth
        } else {
            f64::INFINITY
        }
    }

    /// Value, gradient and Hessian; `None` where the depth is not positive. At a zero
    /// numerator (the ratio's kink) the gradient is `-0 e` and the Hessian that of the
    /// ratio's denominator only.
    pub fn second_order(&self, y: &Vector3<f64>) -> Option<SecondOrder> {
        let depth = self.depth_at(y);
        if !(depth > 0.0) {
            return None;
        }
        let n = self.numerator * y + self.numerator_at_origin;
        let g = n.norm();
        let value = g / depth;
        let (grad_g, hess_g) = if g > 0.0 {
            let grad_g = self.numerator.transpose() * (n / g);
            let hess_g =
                (self.numerator.transpose() * self.numerator - grad_g * grad_g.transpose()) / g;
            (grad_g, hess_g)
        } else {
            (Vector3::zeros(), Matrix3::zeros())
        };
        // r d = g: grad r = (grad g - r e) / d, hess r = (hess g - grad r e^T - e grad r^T) / d.
        let gradient = (grad_g - self.depth * value) / depth;
        let cross = gradient * self.depth.transpose();
        let hessian = (hess_g - cross - cross.transpose()) / depth;
        Some(SecondOrder {
            value,
            gradient,
            hessian,
        })
    }
}

/// The largest ratio over the cones; infinite behind any camera.
pub(crate) fn max_ratio(cones: &[RatioCone], y: &Vector3<f64>) -> f64 {
    cones.iter().map(|c| c.value(y)).fold(0.0, f64::max)
}
