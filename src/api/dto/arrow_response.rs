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
use super::point_results::{MethodPoints, PointResults};
use super::triangulate::{CertificateDto, SummaryDto, TriangulateResponse};
use crate::api::error::{ApiError, internal};
use crate::io::arrow::{MethodBatch, OptimalityRow, RESULTS_KEY, ResultColumns, write_results};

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
    write_arrow(&response.methods(), fields)
}

/// The stream of `methods`, with the columns of `fields`.
///
/// # Errors
/// 500: arrow's own errors (none for points the use case built).
pub fn write_arrow(methods: &[MethodPoints], fields: Fields) -> Result<Vec<u8>, ApiError> {
    let any = |f: &dyn Fn(&dyn PointResults, usize) -> bool| {
        methods
            .iter()
            .any(|m| (0..m.points.len()).any(|i| f(m.points, i)))
    };
    let has = |f| fields.contains(f);
    let columns = ResultColumns {
        reprojection_errors_px: has(FieldName::ReprojectionErrorsPx),
        angular_errors_deg: has(FieldName::AngularErrorsDeg),
        depths: has(FieldName::Depths),
        parallax_deg: has(FieldName::ParallaxDeg),
        covariance: has(FieldName::Covariance) && any(&|p, i| p.covariance(i).is_some()),
        optimality: has(FieldName::Optimality) && any(&|p, i| p.optimality(i).is_some()),
    };
    let entries: Vec<MethodEntry> = methods
        .iter()
        .map(|m| MethodEntry {
            method: m.method,
            summary: m.summary,
        })
        .collect();
    let json = serde_json::to_string(&entries).map_err(|e| internal("serialising", e))?;
    let metadata = HashMap::from([(RESULTS_KEY.to_owned(), json)]);
    let batches = methods
        .iter()
        .map(|m| batch(m, columns))
        .collect::<Result<Vec<_>, _>>()?;
    let statuses = StatusDto::ALL.map(StatusDto::name);
    write_results(batches, &statuses, columns, metadata)
        .map_err(|e| internal("writing an arrow stream", e))
}

/// The columns of `result` that `columns` writes.
fn batch<'a>(
    result: &MethodPoints<'a>,
    columns: ResultColumns,
) -> Result<MethodBatch<'a>, ApiError> {
    let points = result.points;
    let len = points.len();
    let mut batch = MethodBatch {
        method: result.method.0.id(),
        positions: (0..len).map(|i| points.position(i)).collect(),
        statuses: (0..len).map(|i| points.status(i) as i8).collect(),
        ..MethodBatch::default()
    };
    if (0..len).any(|i| points.id(i).is_some()) {
        batch.ids = (0..len).map(|i| points.id(i)).collect();
    }
    let lists = |e| internal("writing an arrow stream", e);
    for i in 0..len {
        if columns.reprojection_errors_px {
            let errors = points.reprojection_errors_px(i);
            batch.reprojection_errors_px.push(errors).map_err(lists)?;
        }
        if columns.angular_errors_deg {
            let errors = points.angular_errors_deg(i);
            batch.angular_errors_deg.push(errors).map_err(lists)?;
        }
        if columns.depths {
            batch.depths.push(points.depths(i)).map_err(lists)?;
        }
    }
    if columns.parallax_deg {
        batch.parallax_deg = (0..len).map(|i| points.parallax_deg(i)).collect();
    }
    if columns.covariance {
        batch.covariances = (0..len).map(|i| points.covariance(i).flatten()).collect();
    }
    if columns.optimality {
        batch.optimality = (0..len)
            .map(|i| {
                points.optimality(i).map(|o| OptimalityRow {
                    certificate: certificate(o.certificate),
                    cost: o.cost,
                    gap: o.gap,
                    starts: o.starts.map(|s| s as u64),
                    moved: o.moved,
                })
            })
            .collect();
    }
    Ok(batch)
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
