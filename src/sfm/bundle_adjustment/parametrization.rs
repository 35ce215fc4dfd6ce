//! The free parameters of the cameras, the gauge, and the update of a camera by a step.
//!
//! # Gauge
//! The reprojection errors do not change under a similarity of the world (7 degrees of
//! freedom: rotation, translation, scale). The adjustment holds camera 0's pose (rotation
//! and centre) fixed, which removes the rigid motion, and the distance `D = |c1 - c0|`
//! between the centres of cameras 0 and 1, which removes the scale: a similarity that fixes
//! camera 0's frame is a scaling about `c0`, and it changes `D` unless its scale is 1.
//! Camera 1's centre therefore lives on the sphere of radius `D` about `c0`:
//! `c1 = c0 + D normalize(u + B delta / D)` with `u = (c1 - c0) / D` at the current
//! estimate and `B = [b1 b2]` an orthonormal basis of the plane orthogonal to `u`. The two
//! parameters `delta` are in world units, and `d c1 / d delta = B` at `delta = 0`, since
//! the derivative of `normalize` at `u` is the projection `I - u u^T` and `B` lies in its
//! range. Camera 1 has 5 pose parameters, every other camera 6, camera 0 none.
//!
//! # Local parameters
//! Rotations are updated on the left, `R <- exp([w]x) R` (`w` in radians), centres
//! additively, intrinsics additively in pixels; a step is always taken from the current
//! estimate, so the angle-axis update stays small and away from its singularity.

use nalgebra::{Matrix3, Matrix3x2, SMatrix, Vector3};

use super::{IntrinsicsRefinement, RefinedIntrinsics};
use crate::geometry::{CameraModel, Intrinsics, LensCamera, rotation};

/// The Jacobian of a residual with respect to a camera's full local tangent
/// `[w (3), c (3), fx, fy, cx, cy]`.
pub(crate) type CameraJacobian = SMatrix<f64, 2, 10>;

/// The pose and the intrinsics of one camera during the adjustment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CameraParameters {
    pub(crate) cam_from_world: Matrix3<f64>,
    pub(crate) center_in_world: Vector3<f64>,
    pub(crate) intrinsics: Intrinsics,
}

impl CameraParameters {
    pub(crate) fn of(camera: &LensCamera) -> Self {
        let pinhole = camera.pinhole();
        Self {
            cam_from_world: pinhole.cam_from_world().rotation,
            center_in_world: *pinhole.center(),
            intrinsics: *camera.model().intrinsics(),
        }
    }
}

/// How a camera's centre may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CenterFreedom {
    Fixed,
    Sphere,
    Free,
}

/// Which parameters of one camera are free, and where they sit in the camera block of the
/// step: `[w (3)] [c (3) | delta (2)] [f | fx fy] [cx cy]`, each part present or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CameraLayout {
    pub(crate) offset: usize,
    pub(crate) count: usize,
    rotation: bool,
    center: CenterFreedom,
    /// 0, 1 (`fx = fy = f`) or 2.
    focals: usize,
    principal_point: bool,
}

/// The free parameters of every camera and the gauge.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Parametrization {
    pub(crate) layouts: Vec<CameraLayout>,
    pub(crate) camera_parameters: usize,
    center0: Vector3<f64>,
    distance: f64,
}

/// Whether a model has one focal length (COLMAP's `f, cx, cy, ...` models).
pub(crate) fn has_single_focal(model: &CameraModel) -> bool {
    model.id().param_names().first() == Some(&"f")
}

impl Parametrization {
    pub(crate) fn new(
        cameras: &[LensCamera],
        parameters: &[CameraParameters],
        refinement: &IntrinsicsRefinement,
    ) -> Self {
        let mut offset = 0;
        let layouts = cameras
            .iter()
            .enumerate()
            .map(|(index, camera)| {
                let RefinedIntrinsics {
                    focal,
                    principal_point,
                } = refinement.of(index);
                let center = match index {
                    0 => CenterFreedom::Fixed,
                    1 => CenterFreedom::Sphere,
                    _ => CenterFreedom::Free,
                };
                let focals = match (focal, has_single_focal(camera.model())) {
                    (false, _) => 0,
                    (true, true) => 1,
                    (true, false) => 2,
                };
                let rotation = index != 0;
                let count = if rotation { 3 } else { 0 }
                    + match center {
                        CenterFreedom::Fixed => 0,
                        CenterFreedom::Sphere => 2,
                        CenterFreedom::Free => 3,
                    }
                    + focals
                    + if principal_point { 2 } else { 0 };
                let layout = CameraLayout {
                    offset,
                    count,
                    rotation,
                    center,
                    focals,
                    principal_point,
                };
                offset += count;
                layout
            })
            .collect();
        Self {
            layouts,
            camera_parameters: offset,
            center0: parameters[0].center_in_world,
            distance: (parameters[1].center_in_world - parameters[0].center_in_world).norm(),
        }
    }

    /// `u` and `B` of camera 1's sphere at its current centre.
    fn sphere(&self, center1: &Vector3<f64>) -> (Vector3<f64>, Matrix3x2<f64>) {
        let u = (center1 - self.center0) / self.distance;
        // The axis least aligned with u makes the basis well conditioned.
        let axis = if u.x.abs() <= u.y.abs() && u.x.abs() <= u.z.abs() {
            Vector3::x()
        } else if u.y.abs() <= u.z.abs() {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let b1 = (axis - u * u.dot(&axis)).normalize();
        let b2 = u.cross(&b1);
        (u, Matrix3x2::from_columns(&[b1, b2]))
    }

    /// `B` of camera 1's sphere at camera 1's current parameters `camera1`, for
    /// [`Self::reduce_on`].
    pub(crate) fn sphere_basis(&self, camera1: &CameraParameters) -> Matrix3x2<f64> {
        self.sphere(&camera1.center_in_world).1
    }

    /// The Jacobian with respect to camera `index`'s free parameters (its first
    /// `layout.count` columns) from the one with respect to its full local tangent.
    #[cfg(test)]
    pub(crate) fn reduce(
        &self,
        index: usize,
        camera: &CameraParameters,
        full: &CameraJacobian,
    ) -> CameraJacobian {
        let basis = if self.layouts[index].center == CenterFreedom::Sphere {
            self.sphere_basis(camera)
        } else {
            Matrix3x2::zeros()
        };
        self.reduce_on(index, &basis, full)
    }

    /// [`Self::reduce`] with camera 1's sphere basis `sphere` computed once
    /// ([`Self::sphere_basis`]; unused by the other cameras).
    #[inline]
    pub(crate) fn reduce_on(
        &self,
        index: usize,
        sphere: &Matrix3x2<f64>,
        full: &CameraJacobian,
    ) -> CameraJacobian {
        let layout = &self.layouts[index];
        let mut reduced = CameraJacobian::zeros();
        let mut column = 0;
        if layout.rotation {
            reduced
                .fixed_view_mut::<2, 3>(0, 0)
                .copy_from(&full.fixed_view::<2, 3>(0, 0));
            column = 3;
        }
        match layout.center {
            CenterFreedom::Fixed => {}
            CenterFreedom::Sphere => {
                let by_delta = full.fixed_view::<2, 3>(0, 3) * sphere;
                reduced
                    .fixed_view_mut::<2, 2>(0, column)
                    .copy_from(&by_delta);
                column += 2;
            }
            CenterFreedom::Free => {
                reduced
                    .fixed_view_mut::<2, 3>(0, column)
                    .copy_from(&full.fixed_view::<2, 3>(0, 3));
                column += 3;
            }
        }
        match layout.focals {
            1 => {
                reduced.set_column(column, &(full.column(6) + full.column(7)));
                column += 1;
            }
            2 => {
                reduced.set_column(column, &full.column(6));
                reduced.set_column(column + 1, &full.column(7));
                column += 2;
            }
            _ => {}
        }
        if layout.principal_point {
            reduced.set_column(column, &full.column(8));
            reduced.set_column(column + 1, &full.column(9));
        }
        reduced
    }

    /// Camera `index` moved by its block of the step, `None` when a focal length would not
    /// stay positive.
    pub(crate) fn retract(
        &self,
        index: usize,
        camera: &CameraParameters,
        step: &[f64],
    ) -> Option<CameraParameters> {
        let layout = &self.layouts[index];
        let step = &step[layout.offset..layout.offset + layout.count];
        let mut moved = *camera;
        let mut at = 0;
        if layout.rotation {
            let w = Vector3::new(step[0], step[1], step[2]);
            moved.cam_from_world = rotation::exp(&w) * camera.cam_from_world;
            at = 3;
        }
        match layout.center {
            CenterFreedom::Fixed => {}
            CenterFreedom::Sphere => {
                let (u, basis) = self.sphere(&camera.center_in_world);
                let delta = nalgebra::Vector2::new(step[at], step[at + 1]);
                let direction = (u + basis * delta / self.distance).normalize();
                moved.center_in_world = self.center0 + direction * self.distance;
                at += 2;
            }
            CenterFreedom::Free => {
                moved.center_in_world += Vector3::new(step[at], step[at + 1], step[at + 2]);
                at += 3;
            }
        }
        match layout.focals {
            1 => {
                moved.intrinsics.fx += step[at];
                moved.intrinsics.fy += step[at];
                at += 1;
            }
            2 => {
                moved.intrinsics.fx += step[at];
                moved.intrinsics.fy += step[at + 1];
                at += 2;
            }
            _ => {}
        }
        if layout.principal_point {
            moved.intrinsics.cx += step[at];
            moved.intrinsics.cy += step[at + 1];
        }
        (moved.intrinsics.fx > 0.0 && moved.intrinsics.fy > 0.0).then_some(moved)
    }

    /// The values whose norm scales the step test: free centres and intrinsics.
    pub(crate) fn squared_norm(&self, index: usize, camera: &CameraParameters) -> f64 {
        let layout = &self.layouts[index];
        let mut sum = 0.0;
        if layout.center != CenterFreedom::Fixed {
            sum += camera.center_in_world.norm_squared();
        }
        let k = &camera.intrinsics;
        match layout.focals {
            1 => sum += k.fx * k.fx,
            2 => sum += k.fx * k.fx + k.fy * k.fy,
            _ => {}
        }
        if layout.principal_point {
            sum += k.cx * k.cx + k.cy * k.cy;
        }
        sum
    }
}
