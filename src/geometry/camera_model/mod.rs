//! Camera models with lens distortion: COLMAP's models by name and parameter order
//! (`src/colmap/sensor/models.h`) and OpenCV's `distortion` form, with iterative,
//! round-trip-checked undistortion.

mod error;
mod fisheye;
mod lens;
mod model;
mod opencv;
mod pinhole;
mod radial;
mod thin_prism;

pub use error::{CameraModelError, ProjectionError, SUPPORTED_COLMAP_NAMES, UndistortionError};
pub use model::{CameraModel, CameraModelId, ROUND_TRIP_TOLERANCE_PX};
