use thiserror::Error;

/// The COLMAP model names `CameraModel::from_colmap` accepts, in COLMAP's id order.
pub const SUPPORTED_COLMAP_NAMES: &str = "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, \
     OPENCV, OPENCV_FISHEYE, FULL_OPENCV, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, \
     THIN_PRISM_FISHEYE";

/// Why a camera model was rejected when it was built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CameraModelError {
    #[error("unknown camera model {name} (supported: {SUPPORTED_COLMAP_NAMES})")]
    UnknownModel { name: String },
    #[error("camera model {name} is not supported (supported: {SUPPORTED_COLMAP_NAMES})")]
    UnsupportedModel { name: &'static str },
    #[error("unknown camera model id {id} (supported: {SUPPORTED_COLMAP_NAMES})")]
    UnknownModelId { id: i64 },
    #[error("{model} takes {expected} params ({}), got {got}", .names.join(", "))]
    ParamCount {
        model: &'static str,
        expected: usize,
        names: &'static [&'static str],
        got: usize,
    },
    #[error(
        "distortion takes 4, 5, 8 or 12 coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4]]]), got {got}"
    )]
    DistortionCount { got: usize },
    /// `index` is the position in `params` (COLMAP) or in `distortion` (OpenCV form).
    #[error("{model} param {name} (index {index}) is not a finite number")]
    NonFiniteParam {
        model: &'static str,
        index: usize,
        name: &'static str,
    },
    #[error("{model} focal length {name} must be positive, got {value}")]
    NonPositiveFocal {
        model: &'static str,
        index: usize,
        name: &'static str,
        value: f64,
    },
    #[error("{model} skew must be a finite number, got {value}")]
    NonFiniteSkew { model: &'static str, value: f64 },
    #[error("image width and height must be positive, got {width} x {height}")]
    EmptyImage { width: u64, height: u64 },
}

/// Why a point in camera coordinates has no pixel.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ProjectionError {
    /// A perspective model images only `z > 0`; every model rejects the zero vector.
    #[error("point is not in front of the camera")]
    NotInFront,
    /// Beyond the first fold of the radial distortion (or, for fisheye models, at or beyond
    /// 180 degrees off axis), where the model is no longer one-to-one.
    #[error("point lies outside the valid field of the lens model")]
    OutsideValidField,
    #[error("point is not a finite number or its pixel overflows")]
    NonFinite,
}

/// Why a pixel has no ray: the observation status `undistortion_failed`, never a NaN.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum UndistortionError {
    #[error("pixel is not a finite number")]
    NonFinitePixel,
    /// The distorted radius exceeds the image of the lens's valid field: no ray of the
    /// model reaches this pixel.
    #[error(
        "pixel lies outside the image of the lens's valid field (distorted radius {distorted_radius:.4} >= {max_distorted_radius:.4} in normalised units)"
    )]
    OutsideValidField {
        distorted_radius: f64,
        max_distorted_radius: f64,
    },
    #[error("undistortion did not converge in {iterations} iterations")]
    NotConverged { iterations: usize },
    /// Newton reached a preimage where the distortion is folded over (its Jacobian is
    /// singular or reverses orientation) or beyond the first radial fold.
    #[error("undistortion reached a fold of the distortion, not the lens's ray")]
    Fold,
    #[error("undistortion round trip is off by {residual_px:.2e} px (at most 1e-9 px)")]
    RoundTrip { residual_px: f64 },
    /// A normalised image point `(x / z, y / z)` was asked for a ray with `z <= 0`
    /// (fisheye beyond 90 degrees).
    #[error("the ray of this pixel does not point in front of the camera")]
    NotInFront,
}
