use nalgebra::Vector3;

use super::centres::COINCIDENT;
use super::{TriangulationError, View};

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

/// Largest `|m0 x m1| / (|m0| |m1|)` (sine of the angle between two rays) treated as
/// parallel: about 1.8e-7 rad, the same bound as the mid-point's `det(sum A_i) <= 1e-15
/// tr(sum A_i)^3` for two views.
pub(crate) const PARALLEL_SINE: f64 = 1.8e-7;

/// Checks that the two camera centres are distinct: `|t01| > 1e-12 |t1|` (with `t01` the
/// centre of camera 0 in camera-1 coordinates), exactly `t01 != 0` when `t1 = 0`.
///
/// # Errors
/// [`TriangulationError::Degenerate`] for coincident centres.
pub(crate) fn check_baseline(
    t01: &Vector3<f64>,
    views: &[View<'_>],
) -> Result<(), TriangulationError> {
    let scale = views[0]
        .camera
        .cam_from_world()
        .translation
        .norm_squared()
        .max(views[1].camera.cam_from_world().translation.norm_squared());
    if t01.norm_squared() <= 1e-24 * scale {
        Err(COINCIDENT)
    } else {
        Ok(())
    }
}

/// The point where two coplanar rays meet (Lee & Civera, ICCV 2019, eq. 11), camera-1 frame.
///
/// # Method
/// Ray 0 is `t + l0 m0`, ray 1 is `l1 m1` (directions of any length). With `z = m1 x m0`:
/// `l0 = z.(t x m1) / |z|^2`, `l1 = z.(t x m0) / |z|^2`, `X = t + l0 m0`. For rays that
/// are not exactly coplanar `X` is the point of ray 0 nearest to ray 1.
/// Returns `(X, l0, l1)`; the point is in front of both cameras iff `l0 > 0` and `l1 > 0`
/// (for unit `m0`, `m1` pointing out of the cameras).
///
/// # Reference
/// S. H. Lee, J. Civera, "Closed-form optimal two-view triangulation based on angular
/// errors", ICCV 2019, eq. (11).
///
/// # Degenerate cases
/// Parallel rays (`|z| <= PARALLEL_SINE |m0| |m1|`) give
/// [`TriangulationError::ParallelRays`].
pub(crate) fn point_from_coplanar_rays(
    t: &Vector3<f64>,
    m0: &Vector3<f64>,
    m1: &Vector3<f64>,
) -> Result<(Vector3<f64>, f64, f64), TriangulationError> {
    let z = m1.cross(m0);
    let z2 = z.norm_squared();
    if !(z2 > PARALLEL_SINE * PARALLEL_SINE * m0.norm_squared() * m1.norm_squared()) {
        return Err(TriangulationError::ParallelRays);
    }
    let l0 = z.dot(&t.cross(m1)) / z2;
    let l1 = z.dot(&t.cross(m0)) / z2;
    Ok((t + m0 * l0, l0, l1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coplanar_rays_meet_at_their_intersection() {
        // Ray 0 from t = (1, 0, 0) towards (0, 0, 2); ray 1 from the origin towards it too.
        let point = Vector3::new(0.0, 0.0, 2.0);
        let t = Vector3::new(1.0, 0.0, 0.0);
        let m0 = (point - t) * 0.3;
        let m1 = point * 2.0;
        let (x, l0, l1) = point_from_coplanar_rays(&t, &m0, &m1).unwrap();
        assert!((x - point).norm() < 1e-15, "{x}");
        assert!((l0 - 1.0 / 0.3).abs() < 1e-14 && (l1 - 0.5).abs() < 1e-15);
        assert_eq!(
            point_from_coplanar_rays(&t, &m1, &m1),
            Err(TriangulationError::ParallelRays)
        );
    }
}
