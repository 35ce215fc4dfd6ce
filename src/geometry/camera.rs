use nalgebra::{Matrix3, Matrix3x4, Vector2, Vector3};

use super::{GeometryError, Intrinsics, Pose, Ray, rotation};

/// A calibrated pinhole camera: intrinsics and the `cam_from_world` pose, validated.
///
/// Caches `K^-1`, `R^T`, the centre and its squared norm so that bearings, rays and the
/// baseline checks of triangulation cost a few flops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    intrinsics: Intrinsics,
    cam_from_world: Pose,
    k_inv: Matrix3<f64>,
    world_from_cam_rotation: Matrix3<f64>,
    center_in_world: Vector3<f64>,
    center_norm_squared: f64,
}

impl Camera {
    /// Builds a camera after validating the intrinsics and the pose.
    ///
    /// # Errors
    /// Non-finite numbers, non-positive focal lengths, `R` not a rotation within
    /// [`super::ROTATION_TOLERANCE`].
    pub fn new(intrinsics: Intrinsics, cam_from_world: Pose) -> Result<Self, GeometryError> {
        intrinsics.validate()?;
        cam_from_world.validate()?;
        let center_in_world = cam_from_world.center();
        Ok(Self {
            intrinsics,
            cam_from_world,
            k_inv: intrinsics.inverse_matrix(),
            world_from_cam_rotation: cam_from_world.rotation.transpose(),
            center_in_world,
            center_norm_squared: center_in_world.norm_squared(),
        })
    }

    /// A camera at `center` looking at `target`, with the image `v` axis (rows, downwards)
    /// as close as possible to `-up` and `x = y cross z` (right-handed).
    ///
    /// # Errors
    /// `target == center`, or the viewing direction parallel to `up`.
    pub fn look_at(
        intrinsics: Intrinsics,
        center: Vector3<f64>,
        target: Vector3<f64>,
        up: Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        let forward = target - center;
        if forward.norm() <= f64::EPSILON * center.norm().max(1.0) {
            return Err(GeometryError::LookAtCoincident);
        }
        let z = forward.normalize();
        let down = -(up - z * up.dot(&z));
        if down.norm() <= 1e-12 * up.norm() {
            return Err(GeometryError::LookAtParallelUp);
        }
        let y = down.normalize();
        let x = y.cross(&z);
        let rotation = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
        Self::new(intrinsics, Pose::from_center(rotation, center))
    }

    /// Decomposes `P = s K [R | t]` (any non-zero scale `s`, either sign) by RQ.
    ///
    /// # Method
    /// With `E` the anti-diagonal permutation, the QR factorisation `(E M)^T = Q U` of the
    /// left 3x3 block `M` gives `M = (E U^T E)(E Q^T)`: upper triangular times orthogonal.
    /// Signs are fixed so that `K` has a positive diagonal and `det R = +1`;
    /// `t = K^-1 p4 / s`.
    ///
    /// # Errors
    /// Non-finite entries, a singular left block, a result that is not a valid camera.
    pub fn from_projection_matrix(projection: &Matrix3x4<f64>) -> Result<Self, GeometryError> {
        if projection.iter().any(|x| !x.is_finite()) {
            return Err(GeometryError::NonFinite {
                field: "projection",
            });
        }
        let mut p = *projection;
        let m = p.fixed_view::<3, 3>(0, 0).into_owned();
        let det = m.determinant();
        if det.abs() <= 1e-14 * m.norm().powi(3) || !det.is_finite() {
            return Err(GeometryError::SingularProjection);
        }
        if det < 0.0 {
            p = -p;
        }
        let m = p.fixed_view::<3, 3>(0, 0).into_owned();
        let e = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
        let qr = (e * m).transpose().qr();
        let mut k = e * qr.r().transpose() * e;
        let mut r = e * qr.q().transpose();
        let signs = Matrix3::from_diagonal(&k.diagonal().map(|d| d.signum()));
        k *= signs;
        r = signs * r;
        // det(M) > 0 and diag(K) > 0 imply det(R) = +1.
        let scale = k[(2, 2)];
        let translation =
            k.try_inverse().ok_or(GeometryError::SingularProjection)? * p.column(3).into_owned();
        let k = k / scale;
        let intrinsics = Intrinsics::from_matrix(&k)?;
        Self::new(
            intrinsics,
            Pose::new(rotation::project_to_so3(&r), translation),
        )
    }

    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    pub fn cam_from_world(&self) -> &Pose {
        &self.cam_from_world
    }

    /// `R^T`, the `world_from_cam` rotation.
    pub fn world_from_cam_rotation(&self) -> &Matrix3<f64> {
        &self.world_from_cam_rotation
    }

    pub fn center(&self) -> &Vector3<f64> {
        &self.center_in_world
    }

    /// `|c|^2`, the squared distance of the centre from the world origin.
    pub fn center_norm_squared(&self) -> f64 {
        self.center_norm_squared
    }

    /// `K^-1`.
    pub fn k_inv(&self) -> &Matrix3<f64> {
        &self.k_inv
    }

    /// `P = K [R | t]`.
    pub fn projection_matrix(&self) -> Matrix3x4<f64> {
        let mut rt = Matrix3x4::zeros();
        rt.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.cam_from_world.rotation);
        rt.set_column(3, &self.cam_from_world.translation);
        self.intrinsics.matrix() * rt
    }

    /// `R X + t`.
    pub fn point_in_cam(&self, point_in_world: &Vector3<f64>) -> Vector3<f64> {
        self.cam_from_world.transform(point_in_world)
    }

    /// Depth of a world point: its `z` in camera coordinates.
    pub fn depth(&self, point_in_world: &Vector3<f64>) -> f64 {
        self.point_in_cam(point_in_world).z
    }

    /// Pixel of a world point, or `None` when the point is not strictly in front.
    pub fn project(&self, point_in_world: &Vector3<f64>) -> Option<Vector2<f64>> {
        let point_in_cam = self.point_in_cam(point_in_world);
        (point_in_cam.z > 0.0).then(|| self.intrinsics.project(&point_in_cam))
    }

    /// Unit bearing of a pixel in camera coordinates, `normalize(K^-1 [u, v, 1])`.
    pub fn bearing_in_cam(&self, pixel: &Vector2<f64>) -> Vector3<f64> {
        (self.k_inv * Vector3::new(pixel.x, pixel.y, 1.0)).normalize()
    }

    /// Direction in world coordinates of the ray through a pixel, not normalised:
    /// `R^T K^-1 [u, v, 1]` (camera-frame depth 1). `K^-1` is upper triangular, so only
    /// its five free entries are used.
    #[inline(always)]
    pub fn unnormalised_direction_in_world(&self, pixel: &Vector2<f64>) -> Vector3<f64> {
        let k_inv = &self.k_inv;
        let (u, v) = (pixel.x, pixel.y);
        let in_cam = Vector3::new(
            k_inv[(0, 0)] * u + k_inv[(0, 1)] * v + k_inv[(0, 2)],
            k_inv[(1, 1)] * v + k_inv[(1, 2)],
            1.0,
        );
        self.world_from_cam_rotation * in_cam
    }

    /// Unit direction in world coordinates of the ray through a pixel, `R^T bearing`.
    pub fn direction_in_world(&self, pixel: &Vector2<f64>) -> Vector3<f64> {
        self.world_from_cam_rotation * self.bearing_in_cam(pixel)
    }

    /// The world ray through a pixel, from the camera centre.
    pub fn ray(&self, pixel: &Vector2<f64>) -> Ray {
        Ray {
            origin: self.center_in_world,
            direction: self.direction_in_world(pixel),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_intrinsics() -> Intrinsics {
        Intrinsics::new(300.0, 300.0, 320.0, 240.0)
    }

    #[test]
    fn look_at_points_the_optical_axis_at_the_target_with_rows_going_down() {
        let camera = Camera::look_at(
            paper_intrinsics(),
            Vector3::new(-5.0, -1.0, 0.0),
            Vector3::zeros(),
            Vector3::z(),
        )
        .unwrap();
        let pixel = camera.project(&Vector3::zeros()).unwrap();
        assert!((pixel - Vector2::new(320.0, 240.0)).norm() < 1e-12);
        // A point above the target (world +z) is imaged above the centre: smaller v.
        let above = camera.project(&Vector3::new(0.0, 0.0, 1.0)).unwrap();
        assert!(above.y < 240.0 && (above.x - 320.0).abs() < 1e-9);
        assert!((camera.cam_from_world().rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn look_at_rejects_degenerate_frames() {
        let c = Vector3::new(1.0, 2.0, 3.0);
        let k = paper_intrinsics();
        assert_eq!(
            Camera::look_at(k, c, c, Vector3::z()),
            Err(GeometryError::LookAtCoincident)
        );
        assert_eq!(
            Camera::look_at(k, c, c + Vector3::z(), Vector3::z()),
            Err(GeometryError::LookAtParallelUp)
        );
    }

    #[test]
    fn ray_through_a_projection_passes_through_the_point() {
        let camera = Camera::look_at(
            Intrinsics {
                skew: 0.7,
                ..paper_intrinsics()
            },
            Vector3::new(-10.0, 2.0, -1.0),
            Vector3::new(1.0, 0.5, 0.0),
            Vector3::z(),
        )
        .unwrap();
        let point = Vector3::new(0.3, -0.4, 0.2);
        let ray = camera.ray(&camera.project(&point).unwrap());
        assert!(ray.distance_to_line(&point) < 1e-12);
        assert!((ray.direction.norm() - 1.0).abs() < 1e-15);
        assert!(
            camera.project(&Vector3::new(-20.0, 2.0, -1.0)).is_none(),
            "behind the camera"
        );
    }

    #[test]
    fn projection_matrix_decomposition_recovers_the_camera_for_any_scale() {
        let camera = Camera::new(
            Intrinsics {
                fx: 800.0,
                fy: 780.0,
                cx: 300.0,
                cy: 200.0,
                skew: 2.0,
            },
            Pose::from_center(
                rotation::exp(&Vector3::new(0.3, -1.2, 2.0)),
                Vector3::new(1.0, -2.0, 0.5),
            ),
        )
        .unwrap();
        for scale in [1.0, -3.5, 1e-4] {
            let back =
                Camera::from_projection_matrix(&(camera.projection_matrix() * scale)).unwrap();
            let k_error = (back.intrinsics().matrix() - camera.intrinsics().matrix()).norm();
            assert!(k_error < 1e-9, "scale {scale}: K off by {k_error}");
            let r_error = rotation::angle_between(
                &back.cam_from_world().rotation,
                &camera.cam_from_world().rotation,
            );
            assert!(r_error < 1e-12, "scale {scale}: R off by {r_error}");
            assert!((back.center() - camera.center()).norm() < 1e-10);
        }
    }

    #[test]
    fn projection_matrix_rejects_singular_and_non_finite_input() {
        let mut p = Matrix3x4::zeros();
        p[(0, 0)] = 1.0;
        assert_eq!(
            Camera::from_projection_matrix(&p),
            Err(GeometryError::SingularProjection)
        );
        p[(1, 1)] = f64::NAN;
        assert!(matches!(
            Camera::from_projection_matrix(&p),
            Err(GeometryError::NonFinite { .. })
        ));
    }
}
