use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::GeometryError;

/// Pinhole intrinsics `K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`, in pixels.
///
/// Pixel `(0, 0)` is the centre of the top-left pixel (see the `geometry` module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default)]
    pub skew: f64,
}

impl Intrinsics {
    /// Intrinsics with zero skew.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Self {
            fx,
            fy,
            cx,
            cy,
            skew: 0.0,
        }
    }

    /// The calibration matrix `K`.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.fx, self.skew, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0,
        )
    }

    /// Reads intrinsics from a calibration matrix; `K` is first divided by `K[2][2]`.
    ///
    /// # Errors
    /// Non-finite entries, a non-upper-triangular matrix, `K[2][2] = 0`, non-positive focals.
    pub fn from_matrix(k: &Matrix3<f64>) -> Result<Self, GeometryError> {
        if k.iter().any(|x| !x.is_finite()) {
            return Err(GeometryError::NonFinite {
                field: "intrinsics",
            });
        }
        let scale = k[(2, 2)];
        let tol = 1e-12 * k.abs().max();
        if scale.abs() <= tol
            || k[(1, 0)].abs() > tol
            || k[(2, 0)].abs() > tol
            || k[(2, 1)].abs() > tol
        {
            return Err(GeometryError::NotAnIntrinsicMatrix);
        }
        let k = k / scale;
        let intrinsics = Self {
            fx: k[(0, 0)],
            fy: k[(1, 1)],
            cx: k[(0, 2)],
            cy: k[(1, 2)],
            skew: k[(0, 1)],
        };
        intrinsics.validate()?;
        Ok(intrinsics)
    }

    /// Checks that every number is finite and both focal lengths are positive.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let fields = [
            ("fx", self.fx),
            ("fy", self.fy),
            ("cx", self.cx),
            ("cy", self.cy),
            ("skew", self.skew),
        ];
        for (field, value) in fields {
            if !value.is_finite() {
                return Err(GeometryError::NonFinite { field });
            }
        }
        if self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(GeometryError::NonPositiveFocal {
                fx: self.fx,
                fy: self.fy,
            });
        }
        Ok(())
    }

    /// `K^-1`, in closed form (upper triangular).
    pub fn inverse_matrix(&self) -> Matrix3<f64> {
        let (fx, fy, s, cx, cy) = (self.fx, self.fy, self.skew, self.cx, self.cy);
        Matrix3::new(
            1.0 / fx,
            -s / (fx * fy),
            (s * cy - cx * fy) / (fx * fy),
            0.0,
            1.0 / fy,
            -cy / fy,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Pixel of a point in camera coordinates (`z != 0`; the caller checks the depth).
    pub fn project(&self, point_in_cam: &Vector3<f64>) -> Vector2<f64> {
        let x = point_in_cam.x / point_in_cam.z;
        let y = point_in_cam.y / point_in_cam.z;
        Vector2::new(self.fx * x + self.skew * y + self.cx, self.fy * y + self.cy)
    }

    /// Normalised image coordinates `K^-1 [u, v, 1]^T` (last entry 1).
    pub fn unproject(&self, pixel: &Vector2<f64>) -> Vector3<f64> {
        let y = (pixel.y - self.cy) / self.fy;
        let x = (pixel.x - self.cx - self.skew * y) / self.fx;
        Vector3::new(x, y, 1.0)
    }

    /// The geometric mean of the focal lengths, to convert pixels to angles.
    pub fn mean_focal(&self) -> f64 {
        (self.fx * self.fy).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_point_is_the_pixel_of_the_optical_axis() {
        let k = Intrinsics::new(300.0, 310.0, 320.0, 240.0);
        let pixel = k.project(&Vector3::new(0.0, 0.0, 5.0));
        assert_eq!(pixel, Vector2::new(320.0, 240.0));
    }

    #[test]
    fn pixel_zero_is_the_centre_of_the_top_left_pixel() {
        // With cx = (w - 1) / 2 the optical axis hits the exact centre of a w-wide image
        // whose first pixel centre is u = 0: the pixel convention of the geometry module.
        let (w, h) = (640.0, 480.0);
        let k = Intrinsics::new(300.0, 300.0, (w - 1.0) / 2.0, (h - 1.0) / 2.0);
        let left = k.unproject(&Vector2::new(0.0, 0.0));
        let right = k.unproject(&Vector2::new(w - 1.0, h - 1.0));
        assert!((left.x + right.x).abs() < 1e-15 && (left.y + right.y).abs() < 1e-15);
        assert!(
            left.x < 0.0 && left.y < 0.0,
            "u grows right and v grows down"
        );
    }

    #[test]
    fn matrix_round_trips_and_inverse_is_exact() {
        let k = Intrinsics {
            fx: 500.0,
            fy: 480.0,
            cx: 311.0,
            cy: 233.0,
            skew: 1.5,
        };
        assert_eq!(Intrinsics::from_matrix(&k.matrix()).unwrap(), k);
        let product = k.matrix() * k.inverse_matrix();
        assert!((product - Matrix3::identity()).norm() < 1e-13);
        let pixel = Vector2::new(17.0, 400.0);
        let back = k.project(&k.unproject(&pixel));
        assert!((back - pixel).norm() < 1e-12);
    }

    #[test]
    fn rejects_non_positive_focal_and_non_finite_values() {
        assert!(matches!(
            Intrinsics::new(-1.0, 1.0, 0.0, 0.0).validate(),
            Err(GeometryError::NonPositiveFocal { .. })
        ));
        assert_eq!(
            Intrinsics::new(1.0, 1.0, f64::NAN, 0.0).validate(),
            Err(GeometryError::NonFinite { field: "cx" })
        );
        let mut m = Intrinsics::new(1.0, 1.0, 0.0, 0.0).matrix();
        m[(2, 0)] = 0.3;
        assert_eq!(
            Intrinsics::from_matrix(&m),
            Err(GeometryError::NotAnIntrinsicMatrix)
        );
    }
}
