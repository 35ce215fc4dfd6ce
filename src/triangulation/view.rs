use nalgebra::{Matrix2, Matrix6, Vector2};

use crate::geometry::Camera;

/// One observation of a point: the camera and the pixel where the point was seen, with
/// optional uncertainties (used by the `uncertainty` method and by point covariances).
///
/// Build it with [`View::new`] (uncertainties `None`) and the `with_*` methods, so that
/// fields added later keep their defaults.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    pub camera: &'a Camera,
    pub pixel: Vector2<f64>,
    /// Covariance of the pixel error, px^2. `None`: 1 px isotropic
    /// ([`super::noise::DEFAULT_PIXEL_SIGMA`]) wherever an uncertainty is needed.
    pub pixel_covariance: Option<Matrix2<f64>>,
    /// Covariance of the camera pose error `(w, n)` (rotation vector in radians, then centre
    /// in world units), defined by `R_given = R_true exp([w]x)` and `c_given = c_true + n`
    /// (`R` is `cam_from_world`, so `w` is in world axes). `None`: the pose is exact.
    pub pose_covariance: Option<Matrix6<f64>>,
}

impl<'a> View<'a> {
    pub fn new(camera: &'a Camera, pixel: Vector2<f64>) -> Self {
        Self {
            camera,
            pixel,
            pixel_covariance: None,
            pose_covariance: None,
        }
    }

    /// Sets the pixel covariance (px^2).
    pub fn with_pixel_covariance(mut self, covariance: Matrix2<f64>) -> Self {
        self.pixel_covariance = Some(covariance);
        self
    }

    /// Sets an isotropic pixel noise of `sigma` px per coordinate.
    pub fn with_pixel_sigma(self, sigma: f64) -> Self {
        self.with_pixel_covariance(Matrix2::identity() * (sigma * sigma))
    }

    /// Sets the 6x6 pose covariance on `(rotation vector, centre)`.
    pub fn with_pose_covariance(mut self, covariance: Matrix6<f64>) -> Self {
        self.pose_covariance = Some(covariance);
        self
    }

    /// Sets an isotropic pose noise: `position_sigma` world units and
    /// `rotation_sigma_per_axis` radians on each axis of the rotation vector (see
    /// [`pose_covariance_from_sigmas`]).
    pub fn with_pose_sigmas(self, position_sigma: f64, rotation_sigma_per_axis: f64) -> Self {
        self.with_pose_covariance(pose_covariance_from_sigmas(
            position_sigma,
            rotation_sigma_per_axis,
        ))
    }
}

/// Isotropic pose covariance in the layout of [`View::pose_covariance`]:
/// `rotation_sigma_per_axis^2 I3` on the rotation vector, `position_sigma^2 I3` on the
/// centre, no correlation.
pub fn pose_covariance_from_sigmas(
    position_sigma: f64,
    rotation_sigma_per_axis: f64,
) -> Matrix6<f64> {
    let mut covariance = Matrix6::zeros();
    for k in 0..3 {
        covariance[(k, k)] = rotation_sigma_per_axis * rotation_sigma_per_axis;
        covariance[(k + 3, k + 3)] = position_sigma * position_sigma;
    }
    covariance
}
