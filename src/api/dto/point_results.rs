//! Read access to one method's triangulated points, held either as [`PointResultDto`]s (a
//! parsed document) or as the library's [`PointColumns`] (a fresh triangulation): the JSON
//! and Arrow writers and the summary read both through [`PointResults`].

use super::method::{MethodId, StatusDto};
use super::triangulate::{
    MethodResultDto, OptimalityDto, PointResultDto, SummaryDto, TriangulateResponse,
};
use crate::triangulation::PointColumns;

/// The points of one method, point `i` for `i < len()`.
pub trait PointResults: Sync {
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn id(&self, i: usize) -> Option<&str>;
    fn position(&self, i: usize) -> Option<[f64; 3]>;
    fn status(&self, i: usize) -> StatusDto;
    fn reprojection_errors_px(&self, i: usize) -> &[Option<f64>];
    fn angular_errors_deg(&self, i: usize) -> &[f64];
    fn depths(&self, i: usize) -> &[f64];
    fn parallax_deg(&self, i: usize) -> Option<f64>;
    /// `None`: the point has no `covariance` field; `Some(None)`: a null one.
    fn covariance(&self, i: usize) -> Option<Option<[[f64; 3]; 3]>>;
    fn optimality(&self, i: usize) -> Option<OptimalityDto>;
}

/// One method's points with their summary, as a response lists them.
#[derive(Clone, Copy)]
pub struct MethodPoints<'a> {
    pub method: MethodId,
    pub points: &'a dyn PointResults,
    pub summary: &'a SummaryDto,
}

impl std::fmt::Debug for MethodPoints<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MethodPoints")
            .field("method", &self.method)
            .field("points", &self.points.len())
            .field("summary", self.summary)
            .finish()
    }
}

impl TriangulateResponse {
    /// Every method's points, in response order.
    pub fn methods(&self) -> Vec<MethodPoints<'_>> {
        self.results.iter().map(MethodResultDto::points).collect()
    }
}

impl MethodResultDto {
    pub fn points(&self) -> MethodPoints<'_> {
        MethodPoints {
            method: self.method,
            points: &self.points,
            summary: &self.summary,
        }
    }
}

impl PointResults for Vec<PointResultDto> {
    fn len(&self) -> usize {
        self.as_slice().len()
    }
    fn id(&self, i: usize) -> Option<&str> {
        self[i].id.as_deref()
    }
    fn position(&self, i: usize) -> Option<[f64; 3]> {
        self[i].position
    }
    fn status(&self, i: usize) -> StatusDto {
        self[i].status
    }
    fn reprojection_errors_px(&self, i: usize) -> &[Option<f64>] {
        &self[i].reprojection_errors_px
    }
    fn angular_errors_deg(&self, i: usize) -> &[f64] {
        &self[i].angular_errors_deg
    }
    fn depths(&self, i: usize) -> &[f64] {
        &self[i].depths
    }
    fn parallax_deg(&self, i: usize) -> Option<f64> {
        self[i].parallax_deg
    }
    fn covariance(&self, i: usize) -> Option<Option<[[f64; 3]; 3]>> {
        self[i].covariance
    }
    fn optimality(&self, i: usize) -> Option<OptimalityDto> {
        self[i].optimality
    }
}

/// A method's [`PointColumns`] with the request's point ids.
#[derive(Debug, Clone, Copy)]
pub struct ColumnPoints<'a> {
    /// One per point, or empty when no point has an id.
    pub ids: &'a [Option<String>],
    pub columns: &'a PointColumns,
    /// Every point has a `covariance` field (`options.covariance`), null where it has none.
    pub covariance: bool,
}

impl PointResults for ColumnPoints<'_> {
    fn len(&self) -> usize {
        self.columns.len()
    }
    fn id(&self, i: usize) -> Option<&str> {
        self.ids.get(i).and_then(Option::as_deref)
    }
    fn position(&self, i: usize) -> Option<[f64; 3]> {
        self.columns.positions[i]
    }
    fn status(&self, i: usize) -> StatusDto {
        self.columns.statuses[i].into()
    }
    fn reprojection_errors_px(&self, i: usize) -> &[Option<f64>] {
        &self.columns.reprojection_errors_px[self.columns.views(i)]
    }
    fn angular_errors_deg(&self, i: usize) -> &[f64] {
        &self.columns.angular_errors_deg[self.columns.views(i)]
    }
    fn depths(&self, i: usize) -> &[f64] {
        &self.columns.depths[self.columns.views(i)]
    }
    fn parallax_deg(&self, i: usize) -> Option<f64> {
        self.columns.parallax_deg[i]
    }
    fn covariance(&self, i: usize) -> Option<Option<[[f64; 3]; 3]>> {
        let covariance = self
            .columns
            .covariance(i)
            .map(|c| std::array::from_fn(|r| std::array::from_fn(|k| c[(r, k)])));
        (self.covariance || covariance.is_some()).then_some(covariance)
    }
    fn optimality(&self, i: usize) -> Option<OptimalityDto> {
        self.columns.optimality(i).map(OptimalityDto::from)
    }
}

impl PointResultDto {
    /// Point `i` of `points` as its DTO.
    pub fn of(points: &dyn PointResults, i: usize) -> Self {
        Self {
            id: points.id(i).map(str::to_owned),
            position: points.position(i),
            status: points.status(i),
            reprojection_errors_px: points.reprojection_errors_px(i).to_vec(),
            angular_errors_deg: points.angular_errors_deg(i).to_vec(),
            depths: points.depths(i).to_vec(),
            parallax_deg: points.parallax_deg(i),
            covariance: points.covariance(i),
            optimality: points.optimality(i),
        }
    }
}

impl MethodPoints<'_> {
    /// The method's result as its DTO.
    pub fn to_dto(&self) -> MethodResultDto {
        MethodResultDto {
            method: self.method,
            points: (0..self.points.len())
                .map(|i| PointResultDto::of(self.points, i))
                .collect(),
            summary: self.summary.clone(),
        }
    }
}

impl SummaryDto {
    /// Status counts and reprojection statistics of `points`.
    pub fn of(points: &dyn PointResults) -> Self {
        let mut counts = [0usize; StatusDto::ALL.len()];
        let (mut sum, mut n, mut max) = (0.0, 0usize, None::<f64>);
        for i in 0..points.len() {
            counts[points.status(i) as usize] += 1;
            if points.position(i).is_none() {
                continue;
            }
            for e in points.reprojection_errors_px(i).iter().flatten().copied() {
                sum += e;
                n += 1;
                max = Some(max.map_or(e, |m| m.max(e)));
            }
        }
        let count = |status: StatusDto| counts[status as usize];
        Self {
            points: points.len(),
            ok: count(StatusDto::Ok),
            behind_camera: count(StatusDto::BehindCamera),
            low_parallax: count(StatusDto::LowParallax),
            degenerate: count(StatusDto::Degenerate),
            not_converged: count(StatusDto::NotConverged),
            undistortion_failed: count(StatusDto::UndistortionFailed),
            mean_reprojection_error_px: (n > 0).then(|| sum / n as f64),
            max_reprojection_error_px: max,
        }
    }
}
