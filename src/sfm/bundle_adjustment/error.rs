use thiserror::Error;

/// Why a bundle adjustment was not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BundleAdjustmentError {
    #[error("options.{field}: {reason}")]
    InvalidOption {
        field: &'static str,
        reason: &'static str,
    },
    #[error("bundle adjustment needs at least 2 cameras, got {got}")]
    TooFewCameras { got: usize },
    #[error(
        "options.refine_intrinsics: {got} per-camera entries for {cameras} cameras (give one per camera)"
    )]
    IntrinsicsRefinementCount { got: usize, cameras: usize },
    #[error("points[{point}]: not a finite position")]
    NonFinitePoint { point: usize },
    #[error("observations[{observation}]: pixel is not finite")]
    NonFinitePixel { observation: usize },
    #[error(
        "observations[{observation}]: camera index {camera} out of range (there are {cameras} cameras)"
    )]
    UnknownCamera {
        observation: usize,
        camera: usize,
        cameras: usize,
    },
    #[error(
        "observations[{observation}]: point index {point} out of range (there are {points} points)"
    )]
    UnknownPoint {
        observation: usize,
        point: usize,
        points: usize,
    },
    #[error("points[{point}]: needs at least 2 observations, got {got}")]
    TooFewObservations { point: usize, got: usize },
    #[error("cameras[{camera}]: no observations")]
    UnobservedCamera { camera: usize },
    #[error(
        "cameras[0] and cameras[1] share their centre: the scale gauge (their distance) is undefined"
    )]
    CoincidentGaugeCameras,
    #[error("observations[{observation}]: the point does not project in the starting cameras")]
    InitialProjection { observation: usize },
    #[error(
        "the information matrix is singular: the observations do not determine every point and camera"
    )]
    SingularInformation,
    #[error(
        "pixel_sigma_px: {residuals} residuals do not exceed the {parameters} free parameters, so the pixel noise cannot be estimated (give it)"
    )]
    TooFewResiduals { residuals: usize, parameters: usize },
    #[error("cameras[{camera}]: the refined camera is not valid: {reason}")]
    InvalidRefinedCamera { camera: usize, reason: String },
}
