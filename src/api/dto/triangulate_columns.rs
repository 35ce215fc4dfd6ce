//! A triangulation's result held column by column: what the use case gives, written to
//! JSON or Arrow through [`PointResults`] without a DTO per point, and
//! turned into a [`TriangulateResponse`] where a caller needs the document's types.

use super::method::MethodId;
use super::point_results::{ColumnPoints, MethodPoints};
use super::triangulate::{SummaryDto, TriangulateResponse};
use crate::triangulation::PointColumns;

/// One method's points and their summary.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodColumns {
    pub method: MethodId,
    pub points: PointColumns,
    pub summary: SummaryDto,
}

/// Every method's result, in request order, with the request's point ids.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangulatedColumns {
    /// One per point, or empty when no point has an id.
    pub ids: Vec<Option<String>>,
    /// Every point has a `covariance` field (`options.covariance`), null where it has none.
    pub covariance: bool,
    pub results: Vec<MethodColumns>,
}

impl TriangulatedColumns {
    /// The points of `method`'s result, with the ids.
    pub fn points<'a>(&'a self, result: &'a MethodColumns) -> ColumnPoints<'a> {
        ColumnPoints {
            ids: &self.ids,
            columns: &result.points,
            covariance: self.covariance,
        }
    }

    /// The result as the writers take it; `views` must outlive it.
    pub fn methods<'a>(&'a self, views: &'a [ColumnPoints<'a>]) -> Vec<MethodPoints<'a>> {
        self.results
            .iter()
            .zip(views)
            .map(|(result, points)| MethodPoints {
                method: result.method,
                points,
                summary: &result.summary,
            })
            .collect()
    }

    /// The column views of every method, in order (for [`Self::methods`]).
    pub fn views(&self) -> Vec<ColumnPoints<'_>> {
        self.results.iter().map(|r| self.points(r)).collect()
    }

    /// The result as the document's types.
    pub fn to_response(&self) -> TriangulateResponse {
        let views = self.views();
        TriangulateResponse {
            results: self
                .methods(&views)
                .iter()
                .map(MethodPoints::to_dto)
                .collect(),
        }
    }
}

impl MethodColumns {
    /// `points` of `method`, summarised.
    pub fn new(
        method: MethodId,
        points: PointColumns,
        ids: &[Option<String>],
        covariance: bool,
    ) -> Self {
        let view = ColumnPoints {
            ids,
            columns: &points,
            covariance,
        };
        let summary = SummaryDto::of(&view);
        Self {
            method,
            points,
            summary,
        }
    }
}
