use thiserror::Error;

/// Why a camera, a pose or intrinsics were rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    #[error("{field}: not a finite number")]
    NonFinite { field: &'static str },
    #[error("not a rotation: det = {det:.3}")]
    NotRightHanded { det: f64 },
    #[error("not a rotation: |R^T R - I| = {deviation:.3e} exceeds {tolerance:.0e}")]
    NotOrthonormal { deviation: f64, tolerance: f64 },
    #[error(
        "quaternion [w, x, y, z] has norm {norm}, not 1 within {tolerance:.0e} (give a unit quaternion)"
    )]
    NonUnitQuaternion { norm: f64, tolerance: f64 },
    #[error("focal lengths must be positive, got fx = {fx}, fy = {fy}")]
    NonPositiveFocal { fx: f64, fy: f64 },
    #[error("intrinsic matrix is not upper triangular with K[2][2] = 1")]
    NotAnIntrinsicMatrix,
    #[error("projection matrix has a singular left 3x3 block")]
    SingularProjection,
    #[error("look-at target coincides with the camera centre")]
    LookAtCoincident,
    #[error("look-at direction is parallel to the up vector")]
    LookAtParallelUp,
}
