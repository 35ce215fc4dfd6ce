//! [`Method::triangulate`]: each method id to the triangulator that implements it.

use super::{AngularL1, AngularL2, AngularLinf, Dlt, Irmp, Lindstrom, Linf, WeightedMidpoint};
use super::{
    Estimate, L1, L2, Method, Midpoint, TriangulationError, TriangulationOptions, Triangulator,
    Uncertainty, View,
};

impl Method {
    /// Triangulates one point with this method (view count and pixels checked first).
    pub fn triangulate(
        self,
        views: &[View<'_>],
        options: &TriangulationOptions,
    ) -> Result<Estimate, TriangulationError> {
        match self {
            Method::Midpoint => Midpoint.triangulate(views),
            Method::L2 => L2 { options: *options }.triangulate(views),
            Method::L1 => L1.triangulate(views),
            Method::Linf => Linf.triangulate(views),
            Method::Uncertainty => Uncertainty::from_options(options).triangulate(views),
            Method::Irmp => Irmp::new(options).triangulate(views),
            Method::Dlt => Dlt.triangulate(views),
            Method::Lindstrom => Lindstrom.triangulate(views),
            Method::AngularL1 => AngularL1.triangulate(views),
            Method::AngularL2 => AngularL2.triangulate(views),
            Method::AngularLinf => AngularLinf.triangulate(views),
            Method::WeightedMidpoint => WeightedMidpoint.triangulate(views),
        }
    }
}
