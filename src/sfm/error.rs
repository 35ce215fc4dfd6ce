use thiserror::Error;

use crate::geometry::GeometryError;
use crate::geometry::alignment::AlignmentError;
use crate::triangulation::{Method, TriangulationError};

/// Why a relative pose or a reconstruction could not be estimated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SfmError {
    #[error("a reconstruction needs at least 2 cameras, got {got}")]
    TooFewCameras { got: usize },
    #[error("intrinsics[{camera}]: {source}")]
    InvalidIntrinsics {
        camera: usize,
        source: GeometryError,
    },
    #[error(
        "tracks[{track}].observations[{observation}]: camera index {camera} out of range (there are {cameras} cameras)"
    )]
    UnknownCamera {
        track: usize,
        observation: usize,
        camera: usize,
        cameras: usize,
    },
    #[error(
        "tracks[{track}].observations[{observation}]: camera {camera} is observed twice in one track"
    )]
    DuplicateObservation {
        track: usize,
        observation: usize,
        camera: usize,
    },
    #[error("tracks[{track}].observations[{observation}]: pixel is not a finite number")]
    NonFiniteObservation { track: usize, observation: usize },
    #[error("tracks[{track}]: a track needs at least 2 observations, got {got}")]
    ShortTrack { track: usize, got: usize },
    #[error("{field}: pixel {index} is not a finite number")]
    NonFinitePixel { field: &'static str, index: usize },
    #[error("correspondences: {first} pixels in the first image but {second} in the second")]
    CorrespondenceCountMismatch { first: usize, second: usize },
    #[error("{solver} needs at least {needed} correspondences, got {got}")]
    TooFewCorrespondences {
        solver: &'static str,
        needed: usize,
        got: usize,
    },
    #[error(
        "cameras {first} and {second} share {got} tracks, {needed} are needed for a relative pose"
    )]
    TooFewSharedTracks {
        first: usize,
        second: usize,
        needed: usize,
        got: usize,
    },
    #[error("{field}: {reason}")]
    InvalidOption { field: &'static str, reason: String },
    #[error("no essential matrix fits the correspondences ({reason})")]
    NoEssentialMatrix { reason: &'static str },
    #[error("no decomposition of the essential matrix puts any point in front of both cameras")]
    NoPointInFront,
    #[error("cameras {first} and {second}: {reason}")]
    PairFailed {
        first: usize,
        second: usize,
        reason: String,
    },
    #[error(
        "viewing graph is disconnected: cameras {unreached:?} share no estimated pair with camera 0"
    )]
    DisconnectedGraph { unreached: Vec<usize> },
    #[error(
        "camera centres are not determined by the translation directions (collinear or too few directions; singular value ratio {ratio:.1e})"
    )]
    UndeterminedCenters { ratio: f64 },
    #[error("rotation averaging failed: {reason}")]
    RotationAveraging { reason: &'static str },
    #[error("ground_truth.{field}: expected {expected} entries, got {got}")]
    GroundTruthLength {
        field: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("ground_truth.cameras[{camera}]: {source}")]
    InvalidGroundTruthCamera {
        camera: usize,
        source: GeometryError,
    },
    #[error("ground_truth.points[{index}]: not a finite point")]
    NonFiniteGroundTruthPoint { index: usize },
    #[error("method {method}, tracks[{track}]: {source}")]
    Triangulation {
        method: Method,
        track: usize,
        source: TriangulationError,
    },
    #[error("alignment: {0}")]
    Alignment(#[from] AlignmentError),
    #[error("the reconstruction was stopped by its observer")]
    Stopped,
}
