use nalgebra::Vector3;

use super::View;

/// Two views expressed in the frame of camera 1, as the two-view closed forms use them.
///
/// With `R01 = R1 R0^T` and `t01 = t1 - R01 t0` (camera 0 to camera 1), ray 0 starts at
/// `t01` (camera 0's centre in camera-1 coordinates) with direction `m0 = R01 f0`; ray 1
/// starts at the origin with direction `m1 = f1`. `f0`, `f1` are unit bearings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeRays {
    pub t01: Vector3<f64>,
    pub m0: Vector3<f64>,
    pub m1: Vector3<f64>,
}

impl RelativeRays {
    /// The relative rays of the first two views.
    pub fn new(views: &[View<'_>]) -> Self {
        let (v0, v1) = (&views[0], &views[1]);
        let (p0, p1) = (v0.camera.cam_from_world(), v1.camera.cam_from_world());
        let r01 = p1.rotation * p0.rotation.transpose();
        let t01 = p1.translation - r01 * p0.translation;
        Self {
            t01,
            m0: r01 * v0.camera.bearing_in_cam(&v0.pixel),
            m1: v1.camera.bearing_in_cam(&v1.pixel),
        }
    }

    /// A point in camera-1 coordinates mapped to the world: `R1^T (x - t1)`.
    pub fn to_world(views: &[View<'_>], point_in_cam1: &Vector3<f64>) -> Vector3<f64> {
        let camera = views[1].camera;
        camera.world_from_cam_rotation() * (point_in_cam1 - camera.cam_from_world().translation)
    }
}
