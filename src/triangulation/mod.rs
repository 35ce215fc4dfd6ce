//! Triangulation: one method per file behind the [`Triangulator`] trait, selected by
//! [`Method`] (stable string ids), with per-point diagnostics and batch processing.
//!
//! Every method takes [`View`]s (a camera and the pixel observed in it) and returns an
//! [`Estimate`]; [`triangulate_point`] adds the diagnostics ([`PointResult`]) and
//! [`triangulate_tracks`] runs many tracks against one camera set in parallel.

mod batch;
mod covariance;
mod diagnostics;
mod epipolar_pencil;
mod error;
mod l1;
mod l2;
mod l2_n_view;
mod l2_two_view;
mod method;
mod midpoint;
pub mod noise;
mod options;
mod triangulator;
mod two_view;
mod uncertainty;
mod view;

pub use batch::{Observation, PARALLEL_THRESHOLD, Track, triangulate_tracks};
pub use covariance::{point_covariance, propagated_covariance};
pub use diagnostics::{
    PointResult, Status, ViewDiagnostics, diagnose, parallax_deg, triangulate_point,
};
pub use error::TriangulationError;
pub use l1::L1;
pub use l2::L2;
pub use method::{Method, MethodInfo, UnknownMethod, ViewCount};
pub use midpoint::Midpoint;
pub use options::TriangulationOptions;
pub use triangulator::{Estimate, Triangulator};
pub use two_view::RelativeRays;
pub use uncertainty::{Uncertainty, cost as uncertainty_cost, fisher_covariance};
pub use view::View;
