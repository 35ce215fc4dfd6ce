use nalgebra::{Matrix2, Vector2, Vector3};

use super::{Camera, CameraModel, GeometryError, Pose, ProjectionError, UndistortionError};

/// A camera with a lens model: the model and the `cam_from_world` pose, with the pinhole
/// camera of the model's `K` and the same pose (what the triangulation methods work with,
/// on undistorted pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensCamera {
    pinhole: Camera,
    model: CameraModel,
}

impl LensCamera {
    /// # Errors
    /// The pose is not valid ([`Pose::validate`]).
    pub fn new(model: CameraModel, cam_from_world: Pose) -> Result<Self, GeometryError> {
        Ok(Self {
            pinhole: Camera::new(*model.intrinsics(), cam_from_world)?,
            model,
        })
    }

    /// A distortion-free camera: the model of the camera's own `K`.
    pub fn from_pinhole(camera: Camera) -> Self {
        let model = CameraModel::from_intrinsics(*camera.intrinsics())
            .expect("a camera's intrinsics are validated when it is built");
        Self {
            pinhole: camera,
            model,
        }
    }

    /// The pinhole camera of the model's `K` and the pose.
    pub fn pinhole(&self) -> &Camera {
        &self.pinhole
    }

    pub fn model(&self) -> &CameraModel {
        &self.model
    }

    /// True when pixels need no undistortion (the model is `K` alone).
    pub fn is_pinhole(&self) -> bool {
        self.model.is_pinhole()
    }

    /// The pixel of a world point in the distorted image.
    ///
    /// # Errors
    /// As [`CameraModel::img_from_cam`].
    pub fn project(&self, point_in_world: &Vector3<f64>) -> Result<Vector2<f64>, ProjectionError> {
        self.model
            .img_from_cam(&self.pinhole.point_in_cam(point_in_world))
    }

    /// The pixel of the pinhole camera ([`LensCamera::pinhole`]) with the same ray as
    /// `pixel` in the distorted image.
    ///
    /// # Errors
    /// As [`CameraModel::undistort_pixel`].
    pub fn undistort_pixel(&self, pixel: &Vector2<f64>) -> Result<Vector2<f64>, UndistortionError> {
        self.model.undistort_pixel(pixel)
    }

    /// `d undistorted / d distorted` at a pixel whose undistorted pixel is `undistorted`:
    /// the inverse of the lens's Jacobian there, for carrying a pixel covariance into the
    /// pinhole image to first order. `None` where the model is singular or fails.
    pub fn undistortion_jacobian(&self, undistorted: &Vector2<f64>) -> Option<Matrix2<f64>> {
        if self.is_pinhole() {
            return Some(Matrix2::identity());
        }
        let k = self.model.intrinsics();
        let normalized = Vector2::new(
            (undistorted.x - k.cx - k.skew * (undistorted.y - k.cy) / k.fy) / k.fx,
            (undistorted.y - k.cy) / k.fy,
        );
        let (_, jacobian) = self
            .model
            .img_from_cam_with_jacobian(&Vector3::new(normalized.x, normalized.y, 1.0))
            .ok()?;
        // d distorted / d normalised (the first two columns at z = 1), then through K^-1.
        let distorted_from_normalized = jacobian.fixed_view::<2, 2>(0, 0).into_owned();
        let k2 = Matrix2::new(k.fx, k.skew, 0.0, k.fy);
        (distorted_from_normalized * k2.try_inverse()?).try_inverse()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    fn opencv_camera() -> LensCamera {
        let model = CameraModel::from_colmap(
            "OPENCV",
            &[800.0, 790.0, 320.0, 240.0, -0.28, 0.09, 0.0012, -0.0007],
            640,
            480,
        )
        .unwrap();
        let pose = Pose::from_center(
            rotation::exp(&Vector3::new(0.1, -0.2, 0.05)),
            Vector3::new(0.3, -0.1, -4.0),
        );
        LensCamera::new(model, pose).unwrap()
    }

    #[test]
    fn an_undistorted_pixel_is_the_pinhole_projection_of_the_same_point() {
        let camera = opencv_camera();
        let point = Vector3::new(0.4, -0.3, 0.5);
        let distorted = camera.project(&point).unwrap();
        let undistorted = camera.undistort_pixel(&distorted).unwrap();
        let pinhole = camera.pinhole().project(&point).unwrap();
        assert!(
            (undistorted - pinhole).norm() < 1e-9,
            "{undistorted} vs {pinhole}"
        );
    }

    #[test]
    fn undistortion_jacobian_matches_central_differences() {
        let camera = opencv_camera();
        let pixel = Vector2::new(600.0, 50.0);
        let undistorted = camera.undistort_pixel(&pixel).unwrap();
        let jacobian = camera.undistortion_jacobian(&undistorted).unwrap();
        let h = 1e-4;
        for axis in 0..2 {
            let mut step = Vector2::zeros();
            step[axis] = h;
            let forward = camera.undistort_pixel(&(pixel + step)).unwrap();
            let backward = camera.undistort_pixel(&(pixel - step)).unwrap();
            let numeric = (forward - backward) / (2.0 * h);
            let analytic = jacobian.column(axis);
            assert!(
                (numeric - analytic).norm() < 1e-6 * analytic.norm(),
                "axis {axis}: {numeric} vs {analytic}"
            );
        }
    }
}
