//! Pure geometry on nalgebra: cameras, poses, rotations, rays.
//!
//! # Conventions
//! - `x_cam = R X + t`: `R` is the `cam_from_world` rotation, `t` the translation; the
//!   camera centre in world coordinates is `c = -R^T t`, so equivalently `x_cam = R (X - c)`.
//! - Pixel coordinates: pixel `(0, 0)` is the centre of the top-left pixel; `u` grows to the
//!   right, `v` grows downwards. An image of width `w` covers `u` in `[-0.5, w - 0.5]`.
//!   The projection is `[u, v, 1]^T ~ K x_cam` with
//!   `K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`.
//! - A bearing is the unit vector `normalize(K^-1 [u, v, 1]^T)` in camera coordinates; the
//!   world ray of a pixel starts at the centre with direction `R^T bearing`.

pub mod alignment;
mod camera;
pub mod camera_model;
mod error;
mod intrinsics;
mod lens_camera;
pub mod polynomial;
mod pose;
mod ray;
pub mod rotation;
mod sampson;

pub use camera::Camera;
pub use camera_model::{
    CameraModel, CameraModelError, CameraModelId, ProjectionError, UndistortionError,
};
pub use error::GeometryError;
pub use intrinsics::Intrinsics;
pub use lens_camera::LensCamera;
pub use pose::{Pose, ROTATION_TOLERANCE};
pub use ray::Ray;
pub use sampson::sampson_residual;
