//! The input of a bundle adjustment and its validation.

use nalgebra::{Vector2, Vector3};

use super::{BundleAdjustmentError, BundleAdjustmentOptions, IntrinsicsRefinement};
use crate::geometry::{Camera, LensCamera};

/// One image measurement: camera `camera` sees point `point` at `pixel`, in the camera
/// model's own (distorted) pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub camera: usize,
    pub point: usize,
    pub pixel: Vector2<f64>,
}

impl Observation {
    pub fn new(camera: usize, point: usize, pixel: Vector2<f64>) -> Self {
        Self {
            camera,
            point,
            pixel,
        }
    }
}

/// Cameras (lens models and `cam_from_world` poses), points in world coordinates and the
/// observations that tie them: the starting point of [`super::adjust`].
///
/// Camera 0 and the distance between the centres of cameras 0 and 1 fix the gauge (see
/// [`super::adjust`]), so the order of the cameras matters.
#[derive(Debug, Clone, PartialEq)]
pub struct BundleAdjustmentProblem {
    pub cameras: Vec<LensCamera>,
    pub points_in_world: Vec<Vector3<f64>>,
    pub observations: Vec<Observation>,
}

impl BundleAdjustmentProblem {
    /// A problem of distortion-free cameras.
    pub fn from_pinhole(
        cameras: &[Camera],
        points_in_world: Vec<Vector3<f64>>,
        observations: Vec<Observation>,
    ) -> Self {
        Self {
            cameras: cameras
                .iter()
                .copied()
                .map(LensCamera::from_pinhole)
                .collect(),
            points_in_world,
            observations,
        }
    }
}

/// The observations grouped by point: `order[start[p]..start[p + 1]]` are point `p`'s.
#[derive(Debug, Clone)]
pub(crate) struct PointTracks {
    pub(crate) start: Vec<usize>,
    pub(crate) order: Vec<usize>,
}

/// Checks the problem against itself and the options; groups the observations by point.
///
/// # Errors
/// Fewer than 2 cameras, non-finite points or pixels, an observation of a camera or a point
/// that does not exist, a point with fewer than 2 observations, a camera without any, the
/// centres of cameras 0 and 1 coinciding, a per-camera intrinsics list of the wrong length.
pub(crate) fn validate(
    problem: &BundleAdjustmentProblem,
    options: &BundleAdjustmentOptions,
) -> Result<PointTracks, BundleAdjustmentError> {
    let cameras = problem.cameras.len();
    if cameras < 2 {
        return Err(BundleAdjustmentError::TooFewCameras { got: cameras });
    }
    if let IntrinsicsRefinement::PerCamera(per_camera) = &options.refine_intrinsics
        && per_camera.len() != cameras
    {
        return Err(BundleAdjustmentError::IntrinsicsRefinementCount {
            got: per_camera.len(),
            cameras,
        });
    }
    let points = problem.points_in_world.len();
    if let Some(point) = problem
        .points_in_world
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(BundleAdjustmentError::NonFinitePoint { point });
    }
    let mut per_point = vec![0usize; points];
    let mut per_camera = vec![0usize; cameras];
    for (observation, o) in problem.observations.iter().enumerate() {
        if !o.pixel.iter().all(|x| x.is_finite()) {
            return Err(BundleAdjustmentError::NonFinitePixel { observation });
        }
        if o.camera >= cameras {
            return Err(BundleAdjustmentError::UnknownCamera {
                observation,
                camera: o.camera,
                cameras,
            });
        }
        if o.point >= points {
            return Err(BundleAdjustmentError::UnknownPoint {
                observation,
                point: o.point,
                points,
            });
        }
        per_point[o.point] += 1;
        per_camera[o.camera] += 1;
    }
    if let Some(point) = per_point.iter().position(|&n| n < 2) {
        return Err(BundleAdjustmentError::TooFewObservations {
            point,
            got: per_point[point],
        });
    }
    if let Some(camera) = per_camera.iter().position(|&n| n == 0) {
        return Err(BundleAdjustmentError::UnobservedCamera { camera });
    }
    let (c0, c1) = (
        problem.cameras[0].pinhole().center(),
        problem.cameras[1].pinhole().center(),
    );
    if !((c1 - c0).norm() > 1e-12 * c0.norm().max(c1.norm())) {
        return Err(BundleAdjustmentError::CoincidentGaugeCameras);
    }
    let mut start = vec![0usize; points + 1];
    for (p, n) in per_point.iter().enumerate() {
        start[p + 1] = start[p] + n;
    }
    let mut next = start.clone();
    let mut order = vec![0usize; problem.observations.len()];
    for (index, o) in problem.observations.iter().enumerate() {
        order[next[o.point]] = index;
        next[o.point] += 1;
    }
    Ok(PointTracks { start, order })
}
