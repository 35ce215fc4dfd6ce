use nalgebra::Vector2;

use crate::geometry::Camera;

/// One observation of a point: the camera and the pixel where the point was seen.
///
/// Build it with [`View::new`] so that fields added later keep their defaults.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    pub camera: &'a Camera,
    pub pixel: Vector2<f64>,
}

impl<'a> View<'a> {
    pub fn new(camera: &'a Camera, pixel: Vector2<f64>) -> Self {
        Self { camera, pixel }
    }
}
