use thiserror::Error;

use super::{Method, ViewCount};

/// Why a point could not be triangulated at all (as opposed to a [`super::Status`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TriangulationError {
    #[error("method {method} takes {expected}, got {got}")]
    WrongViewCount {
        method: Method,
        expected: ViewCount,
        got: usize,
    },
    #[error("observation {view}: pixel is not a finite number")]
    NonFiniteInput { view: usize },
    #[error("observation {view}: camera index {camera} out of range (there are {cameras} cameras)")]
    UnknownCamera {
        view: usize,
        camera: usize,
        cameras: usize,
    },
    #[error("rays are parallel: the point is at infinity or the parallax is too small")]
    ParallelRays,
    #[error("degenerate configuration: {reason}")]
    Degenerate { reason: &'static str },
    #[error("observation {view}: {field} {reason}")]
    InvalidUncertainty {
        view: usize,
        field: &'static str,
        reason: &'static str,
    },
}
