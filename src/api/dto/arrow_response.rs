//! A [`TriangulateResponse`] as an Arrow IPC stream ([`crate::io::arrow::write_results`]):
//! one record batch per method in response order, and under
//! [`crate::io::arrow::RESULTS_KEY`] the JSON list of `{"method", "summary"}`, entry `k`
//! that of batch `k`.
//!
//! `point`, `x`, `y`, `z` and `status` are always there; [`Fields`] selects the other
//! columns (`covariance` when the points have one, the `optimality_*` columns when some
//! point has an optimality).

use std::collections::HashMap;

use serde::Serialize;

use super::fields::{FieldName, Fields};
use super::method::{MethodId, StatusDto};
use super::triangulate::{
    CertificateDto, MethodResultDto, PointResultDto, SummaryDto, TriangulateResponse,
};
use crate::api::error::{ApiError, internal};
use crate::io::arrow::{
    MethodBatch, OptimalityRow, PointRow, RESULTS_KEY, ResultColumns, write_results,
};

/// The per-method entry of the metadata.
#[derive(Debug, Serialize)]
struct MethodEntry<'a> {
    method: MethodId,
    summary: &'a SummaryDto,
}

/// The stream of `response`, with the columns of `fields`.
///
/// # Errors
/// 500: arrow's own errors (none for a response the use case built).
pub fn response_to_arrow(
    response: &TriangulateResponse,
    fields: Fields,
) -> Result<Vec<u8>, ApiError> {
    let points = || response.results.iter().flat_map(|r| &r.points);
    let has = |f| fields.contains(f);
    let columns = ResultColumns {
        reprojection_errors_px: has(FieldName::ReprojectionErrorsPx),
        angular_errors_deg: has(FieldName::AngularErrorsDeg),
        depths: has(FieldName::Depths),
        parallax_deg: has(FieldName::ParallaxDeg),
        covariance: has(FieldName::Covariance) && points().any(|p| p.covariance.is_some()),
        optimality: has(FieldName::Optimality) && points().any(|p| p.optimality.is_some()),
    };
    let entries: Vec<MethodEntry> = response
        .results
        .iter()
        .map(|r| MethodEntry {
            method: r.method,
            summary: &r.summary,
        })
        .collect();
    let json = serde_json::to_string(&entries).map_err(|e| internal("serialising", e))?;
    let metadata = HashMap::from([(RESULTS_KEY.to_owned(), json)]);
    let batches: Vec<MethodBatch> = response.results.iter().map(batch).collect();
    let statuses = StatusDto::ALL.map(StatusDto::name);
    write_results(&batches, &statuses, columns, metadata)
        .map_err(|e| internal("writing an arrow stream", e))
}

fn batch(result: &MethodResultDto) -> MethodBatch<'_> {
    MethodBatch {
        method: result.method.0.id(),
        rows: result.points.iter().enumerate().map(row).collect(),
    }
}

fn row((i, point): (usize, &PointResultDto)) -> PointRow<'_> {
    PointRow {
        point: u32::try_from(i).unwrap_or(u32::MAX),
        id: point.id.as_deref(),
        position: point.position,
        status: StatusDto::ALL
            .iter()
            .position(|s| *s == point.status)
            .map_or(0, |k| k as i8),
        reprojection_errors_px: &point.reprojection_errors_px,
        angular_errors_deg: &point.angular_errors_deg,
        depths: &point.depths,
        parallax_deg: point.parallax_deg,
        covariance: point.covariance.flatten(),
        optimality: point.optimality.map(|o| OptimalityRow {
            certificate: certificate(o.certificate),
            cost: o.cost,
            gap: o.gap,
            starts: o.starts.map(|s| s as u64),
            moved: o.moved,
        }),
    }
}

/// The certificate as the JSON spells it.
fn certificate(certificate: CertificateDto) -> &'static str {
    match certificate {
        CertificateDto::Certified => "certified",
        CertificateDto::Exact => "exact",
        CertificateDto::Bisection => "bisection",
        CertificateDto::NotCertified => "not_certified",
    }
}
