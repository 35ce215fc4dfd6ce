//! Triangulation: one method per file behind the [`Triangulator`] trait, selected by
//! [`Method`] (stable string ids), with per-point diagnostics and batch processing.
//!
//! Every method takes [`View`]s (a camera and the pixel observed in it) and returns an
//! [`Estimate`]; [`triangulate_point`] adds the diagnostics ([`PointResult`]) and
//! [`triangulate_tracks`] runs many tracks against one camera set in parallel;
//! [`triangulate_tracks_through_lenses`] does so for cameras with lens distortion.

mod angular_l1;
mod angular_l2;
mod angular_linf;
mod batch;
mod centres;
mod columns;
mod covariance;
mod diagnostics;
mod dispatch;
mod dlt;
mod epipolar_pencil;
mod error;
mod irmp;
mod l1;
mod l2;
mod l2_certificate;
mod l2_multistart;
mod l2_n_view;
mod l2_pair_starts;
mod l2_two_view;
mod lens;
mod lindstrom;
mod linf;
mod linf_bisection;
mod method;
mod midpoint;
mod minimax;
pub mod noise;
mod optimality;
mod options;
mod ratio_cone;
mod simplex_qp;
mod triangulator;
mod two_view;
mod uncertainty;
mod view;
mod wmidpoint;

pub use angular_l1::AngularL1;
pub use angular_l2::AngularL2;
pub use angular_linf::AngularLinf;
pub use batch::{
    BatchUncertainty, Observation, PARALLEL_THRESHOLD, Track, triangulate_positions,
    triangulate_tracks, triangulate_tracks_with_uncertainty, try_triangulate_tracks,
    try_triangulate_tracks_into_columns,
};
pub use columns::PointColumns;
pub use covariance::{point_covariance, propagated_covariance};
pub use diagnostics::{
    PointResult, Status, ViewDiagnostics, diagnose, parallax_deg, triangulate_point,
};
pub use dlt::Dlt;
pub use error::TriangulationError;
pub use irmp::Irmp;
pub use l1::L1;
pub use l2::L2;
pub use l2_certificate::certifies_global_l2;
pub use l2_multistart::{L2MultiStart, l2_multistart};
pub use lens::triangulate_tracks_through_lenses;
pub use lindstrom::Lindstrom;
pub use linf::{Linf, linf_by_bisection};
pub use method::{Method, MethodInfo, UnknownMethod, ViewCount};
pub use midpoint::Midpoint;
pub use optimality::{Certificate, Optimality};
pub use options::TriangulationOptions;
pub use triangulator::{Estimate, Triangulator};
pub use two_view::RelativeRays;
pub use uncertainty::{Uncertainty, cost as uncertainty_cost, fisher_covariance};
pub use view::View;
pub use wmidpoint::WeightedMidpoint;
