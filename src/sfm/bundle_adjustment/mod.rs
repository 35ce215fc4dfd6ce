//! Bundle adjustment: Levenberg-Marquardt on the reprojection errors of every camera pose
//! and every point (and, on request, each camera's focal length and principal point), the
//! points eliminated by the Schur complement, an optional robust loss, the gauge fixed by
//! camera 0 and the distance between the centres of cameras 0 and 1.
//!
//! # Reference
//! Triggs, McLauchlan, Hartley & Fitzgibbon, "Bundle adjustment — a modern synthesis",
//! Vision Algorithms: Theory and Practice, 2000; Hartley & Zisserman, *Multiple View
//! Geometry*, 2nd ed., appendix 6.

mod chunks;
mod covariance;
mod error;
mod levenberg_marquardt;
mod loss;
mod normal_equations;
mod options;
mod parametrization;
mod problem;
mod projection;

pub use covariance::{PointCovariances, point_covariances};
pub use error::BundleAdjustmentError;
pub use levenberg_marquardt::{Adjustment, BundleAdjustmentReport, Termination, adjust};
pub use options::{BundleAdjustmentOptions, IntrinsicsRefinement, Loss, RefinedIntrinsics};
pub use problem::{BundleAdjustmentProblem, Observation};
