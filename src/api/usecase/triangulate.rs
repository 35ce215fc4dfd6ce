//! Triangulating a [`TriangulateRequest`]: checked into library types, every point
//! triangulated with every method, answered with [`TriangulatedColumns`] (the points of
//! each method column by column) or, chunk by chunk, with the response's point DTOs.
//!
//! `POST /v1/triangulate` runs it at once and the `triangulation` job kind in chunks with
//! progress; both come here, so they check the same things and give the same document. It
//! sits between them and the library: it speaks the wire types of [`crate::api::dto`] but
//! knows neither HTTP nor the job queue.

use std::ops::Range;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::api::config::Limits;
use crate::api::dto::camera::convert_cameras;
use crate::api::dto::method::MethodId;
use crate::api::dto::point::{PointDto, check_view_counts, convert_points};
use crate::api::dto::triangulate::{PointResultDto, TriangulateRequest};
use crate::api::dto::triangulate_columns::{MethodColumns, TriangulatedColumns};
use crate::api::dto::uncertainty::Uncertainties;
use crate::api::error::{ApiError, InvalidKind};
use crate::geometry::{Camera, LensCamera};
use crate::triangulation::{
    Method, PARALLEL_THRESHOLD, PointColumns, PointResult, Track, TriangulationError,
    TriangulationOptions, triangulate_tracks_through_lenses, triangulate_tracks_with_uncertainty,
    try_triangulate_tracks_into_columns,
};

/// A request converted and checked, ready to triangulate.
#[derive(Debug)]
pub struct Prepared<'r> {
    request: &'r TriangulateRequest,
    /// The cameras with their lenses, and their pinhole cameras (`K` and the pose).
    lenses: Vec<LensCamera>,
    cameras: Vec<Camera>,
    /// Some camera has lens distortion: triangulate through the lenses.
    distorted: bool,
    tracks: Vec<Track>,
    uncertainties: Uncertainties,
    options: TriangulationOptions,
}

/// Converts and checks a request: every error `POST /v1/triangulate` and
/// `POST /v1/triangulations` answer with (422 with a pointer), in one place.
pub fn prepare<'r>(
    request: &'r TriangulateRequest,
    limits: &Limits,
) -> Result<Prepared<'r>, ApiError> {
    let (lenses, ids) = convert_cameras(&request.cameras, limits)?;
    let cameras: Vec<Camera> = lenses.iter().map(|lens| *lens.pinhole()).collect();
    let distorted = lenses.iter().any(|lens| !lens.is_pinhole());
    let tracks = convert_points(&request.points, "/points", cameras.len(), &ids, limits)?;
    if request.methods.is_empty() {
        return Err(ApiError::invalid(
            InvalidKind::Method,
            "/methods",
            "give at least one method",
        ));
    }
    check_view_counts(&tracks, "/points", &request.methods)?;
    let uncertainties = check_uncertainties(request, &tracks)?;
    let options = request.options.to_options("/options")?;
    Ok(Prepared {
        request,
        lenses,
        cameras,
        distorted,
        tracks,
        uncertainties,
        options,
    })
}

/// Points triangulated between two looks at the deadline of [`triangulate`]: large enough
/// that rayon's overhead per chunk stays negligible, small enough that a request stops
/// within a fraction of a second of its deadline.
const DEADLINE_CHUNK_POINTS: usize = 65_536;

/// Runs the whole request: validation (422 with a pointer), then every method, in chunks of
/// points; past `deadline` it stops at the next chunk with a 503
/// `/problems/time-budget-exceeded` (`budget` is what the error reports).
pub fn triangulate(
    request: &TriangulateRequest,
    limits: &Limits,
    deadline: Option<(Instant, Duration)>,
) -> Result<TriangulatedColumns, ApiError> {
    let prepared = prepare(request, limits)?;
    let total = request.points.len();
    let ids = prepared.ids();
    let results = request
        .methods
        .iter()
        .map(|&method| {
            let mut points = prepared.empty_columns();
            for start in (0..total).step_by(DEADLINE_CHUNK_POINTS) {
                if let Some((at, budget)) = deadline
                    && Instant::now() > at
                {
                    return Err(ApiError::TimeBudgetExceeded {
                        budget_s: budget.as_secs_f64(),
                        retry_after_s: TIME_BUDGET_RETRY_AFTER_S,
                    });
                }
                let end = (start + DEADLINE_CHUNK_POINTS).min(total);
                prepared.append_columns(method, start..end, &mut points)?;
            }
            Ok(MethodColumns::new(
                method,
                points,
                &ids,
                prepared.options.covariance,
            ))
        })
        .collect::<Result<_, ApiError>>()?;
    Ok(TriangulatedColumns {
        ids,
        covariance: prepared.options.covariance,
        results,
    })
}

/// Seconds a client whose request ran out of time is told to wait: the budget is usually
/// spent by concurrent requests, whose work ends within about that long.
pub const TIME_BUDGET_RETRY_AFTER_S: u64 = 5;

/// The request's uncertainties, validated against its methods.
fn check_uncertainties(
    request: &TriangulateRequest,
    tracks: &[Track],
) -> Result<Uncertainties, ApiError> {
    let uncertainties = Uncertainties::from_request(&request.cameras, &request.points)?;
    let methods: Vec<Method> = request.methods.iter().map(|m| m.0).collect();
    uncertainties.check_rays(tracks, &methods)?;
    Ok(uncertainties)
}

impl Prepared<'_> {
    /// The request's point ids, one per point, or none when no point has one.
    pub fn ids(&self) -> Vec<Option<String>> {
        let points = &self.request.points;
        if points.iter().all(|p| p.id.is_none()) {
            return Vec::new();
        }
        points.iter().map(|p| p.id.clone()).collect()
    }

    /// The results of the request's points in `range` with `method`, in point order.
    ///
    /// # Errors
    /// The library's error on the first point it fails on, pointed at that point (422).
    pub fn points(
        &self,
        method: MethodId,
        range: Range<usize>,
    ) -> Result<Vec<PointResultDto>, ApiError> {
        let results = self.results(method, range.clone())?;
        let points = &self.request.points[range];
        let dto = |(result, point): (PointResult, &PointDto)| self.point_dto(point, result);
        Ok(if results.len() < PARALLEL_THRESHOLD {
            results.into_iter().zip(points).map(dto).collect()
        } else {
            results.into_par_iter().zip(points).map(dto).collect()
        })
    }

    /// Columns with room for every point of the request (as many views each as the first).
    pub fn empty_columns(&self) -> PointColumns {
        let views = self.tracks.first().map_or(0, |t| t.observations.len());
        PointColumns::with_capacity(self.tracks.len(), views)
    }

    /// The results of the points in `range` with `method`, appended to `columns` column by
    /// column (a large range on rayon's pool, without a vector per point).
    ///
    /// # Errors
    /// As [`Self::points`].
    pub fn append_columns(
        &self,
        method: MethodId,
        range: Range<usize>,
        columns: &mut PointColumns,
    ) -> Result<(), ApiError> {
        if self.distorted {
            columns.append(&self.results(method, range)?.into_iter().collect());
            return Ok(());
        }
        let first = range.start;
        let uncertainty = self.uncertainties.batch(first, range.len());
        try_triangulate_tracks_into_columns(
            &self.cameras,
            &self.tracks[range],
            &uncertainty,
            method.0,
            &self.options,
            columns,
        )
        .map_err(|(k, error)| point_error(first + k, error))
    }

    /// The library's results of the points in `range`, or the error of the first that fails.
    fn results(&self, method: MethodId, range: Range<usize>) -> Result<Vec<PointResult>, ApiError> {
        let first = range.start;
        let uncertainty = self.uncertainties.batch(first, range.len());
        let tracks = &self.tracks[range];
        let results = if self.distorted {
            triangulate_tracks_through_lenses(
                &self.lenses,
                tracks,
                &uncertainty,
                method.0,
                &self.options,
            )
        } else {
            triangulate_tracks_with_uncertainty(
                &self.cameras,
                tracks,
                &uncertainty,
                method.0,
                &self.options,
            )
        };
        results
            .into_iter()
            .enumerate()
            .map(|(k, result)| result.map_err(|e| point_error(first + k, e)))
            .collect()
    }

    /// The DTO of a point's result, with `covariance` present (null where it does not exist)
    /// exactly when `options.covariance` asked for it.
    fn point_dto(&self, point: &PointDto, result: PointResult) -> PointResultDto {
        let mut dto = PointResultDto::new(point.id.clone(), result);
        if self.options.covariance {
            dto.covariance.get_or_insert(None);
        }
        dto
    }
}

/// A library error on point `i`, pointed at the observation it names when it names one.
fn point_error(i: usize, error: TriangulationError) -> ApiError {
    let pointer = match error {
        TriangulationError::InvalidUncertainty { view, .. } => {
            format!("/points/{i}/observations/{view}")
        }
        _ => format!("/points/{i}"),
    };
    ApiError::invalid(InvalidKind::Observation, pointer, error)
}

#[cfg(test)]
#[path = "triangulate_tests.rs"]
mod tests;
