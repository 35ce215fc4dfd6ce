//! Calibrated structure from motion: essential matrices (five-point, eight-point), robust estimation
//! (MSAC), relative poses, the viewing graph (rotation and translation averaging) and the
//! reconstruction pipeline with its evaluation against ground truth, and bundle adjustment.
//!
//! Epipolar convention: `x1^T E x0 = 0` for normalised coordinates `x = K^-1 [u, v, 1]^T`,
//! `E = [t]x R` for the relative pose `x_cam1 = R x_cam0 + t`.

pub mod bundle_adjustment;
mod connectivity;
mod eight_point;
mod epipolar;
mod error;
mod evaluation;
mod five_point;
mod pipeline;
mod pipeline_adjustment;
mod ransac;
mod refine;
mod relative_pose;
mod rotation_averaging;
mod solver;
mod translation_averaging;
mod viewing_graph;

pub use connectivity::unreached_from_first;
pub use eight_point::{EIGHT_POINT_MIN, eight_point, project_to_essential};
pub use epipolar::Correspondences;
pub use error::SfmError;
pub use evaluation::{
    CameraError, EstimatedCamera, PointEvaluation, camera_errors, evaluate_points,
    evaluate_positions,
};
pub use five_point::{FIVE_POINT_MIN, five_point};
pub use pipeline::{
    GroundTruth, MethodResult, Reconstruction, ReconstructionInput, ReconstructionOptions, Step,
    reconstruct, reconstruct_observed,
};
pub use pipeline_adjustment::{
    AdjustedCovariances, AdjustedMethod, AdjustmentSettings, adjust_reconstruction,
};
pub use ransac::{EstimationOptions, RansacOptions, TwoViewEstimate, estimate_two_view};
pub use refine::refine_essential;
pub use relative_pose::{
    RelativePose, count_in_front, decompose_essential, ray_depths, relative_pose_from_essential,
};
pub use rotation_averaging::{RelativeRotation, RotationAveraging, average_rotations};
pub use solver::EssentialSolver;
pub use translation_averaging::{CenterDirection, centers_from_directions};
pub use viewing_graph::{PairEdge, SkippedPair, estimate_pairs, global_poses};
