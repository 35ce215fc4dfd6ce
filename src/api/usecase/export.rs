//! A triangulation's result in a download format: the [`TriangulateResponse`] as JSON or
//! an Arrow IPC stream (the request's `fields`), or one method's points as CSV, PLY or a
//! COLMAP model (with the request's cameras).
//!
//! `POST /v1/triangulate?format=`, `GET /v1/jobs/{id}/result?format=` and
//! `trilab triangulate --format` come here; it turns wire types into bytes through
//! [`crate::io`] and knows nothing of HTTP.

use crate::api::config::Limits;
use crate::api::dto::arrow_response::response_to_arrow;
use crate::api::dto::export::Format;
use crate::api::dto::method::StatusDto;
use crate::api::dto::triangulate::{
    MethodResultDto, PointResultDto, TriangulateRequest, TriangulateResponse,
};
use crate::api::dto::triangulate_json::to_json;
use crate::api::error::{ApiError, InvalidKind, internal};
use crate::api::usecase::export_colmap::colmap_zip;
use crate::api::usecase::exported::{is_ok, mean_error};
use crate::io::{CsvRow, PlyPoint, write_csv, write_ply};

/// A result in some format: its bytes, content type and a file name for it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Export {
    pub bytes: Vec<u8>,
    pub content_type: &'static str,
    pub filename: String,
}

/// The result of `request` in `format`, one method's points chosen by `method` (needed when
/// the response has several and the format is not json). `stem` starts the file name
/// (`triangulation` gives `triangulation-midpoint.csv`).
///
/// # Errors
/// 422: a missing or unknown `method`, a camera COLMAP's files cannot hold.
pub fn export(
    request: &TriangulateRequest,
    response: &TriangulateResponse,
    format: Format,
    method: Option<&str>,
    limits: &Limits,
    stem: &str,
) -> Result<Export, ApiError> {
    let fields = request.options.fields.unwrap_or_default();
    if format == Format::Json {
        return Ok(Export {
            bytes: to_json(response, fields).map_err(|e| internal("serialising", e))?,
            content_type: format.content_type(),
            filename: format!("{stem}.json"),
        });
    }
    if format == Format::Arrow {
        let bytes = match method {
            None => response_to_arrow(response, fields)?,
            Some(_) => {
                let one = TriangulateResponse {
                    results: vec![select(response, format, method)?.clone()],
                };
                response_to_arrow(&one, fields)?
            }
        };
        return Ok(Export {
            bytes,
            content_type: format.content_type(),
            filename: format!("{stem}.{}", format.extension()),
        });
    }
    let result = select(response, format, method)?;
    let bytes = match format {
        Format::Json | Format::Arrow | Format::Csv => csv(result).into_bytes(),
        Format::Ply => ply(&result.points, false),
        Format::PlyAscii => ply(&result.points, true),
        Format::Colmap => colmap_zip(request, &result.points, limits)?,
    };
    Ok(Export {
        bytes,
        content_type: format.content_type(),
        filename: format!("{stem}-{}.{}", result.method.0.id(), format.extension()),
    })
}

/// The result of the method `method` names, or the only one.
///
/// # Errors
/// 422 listing the response's methods: `method` missing with several, or not among them.
pub fn select<'a>(
    response: &'a TriangulateResponse,
    format: Format,
    method: Option<&str>,
) -> Result<&'a MethodResultDto, ApiError> {
    let ids: Vec<&str> = response.results.iter().map(|r| r.method.0.id()).collect();
    let found = match method {
        Some(id) => response.results.iter().find(|r| r.method.0.id() == id),
        None if response.results.len() == 1 => response.results.first(),
        None => None,
    };
    found.ok_or_else(|| {
        let reason = match method {
            Some(id) => format!(
                "method '{id}' is not in the result: give method=ID for format {}: one of {}",
                format.id(),
                ids.join(", ")
            ),
            None => format!(
                "give method=ID for format {}: one of {}",
                format.id(),
                ids.join(", ")
            ),
        };
        ApiError::invalid(InvalidKind::Method, "/methods", reason)
    })
}

/// The status as the JSON spells it.
fn status_name(status: StatusDto) -> &'static str {
    match status {
        StatusDto::Ok => "ok",
        StatusDto::BehindCamera => "behind_camera",
        StatusDto::LowParallax => "low_parallax",
        StatusDto::Degenerate => "degenerate",
        StatusDto::NotConverged => "not_converged",
        StatusDto::UndistortionFailed => "undistortion_failed",
    }
}

fn csv(result: &MethodResultDto) -> String {
    let method = result.method.0.id();
    write_csv(result.points.iter().map(|p| CsvRow {
        id: p.id.as_deref(),
        method,
        position: p.position,
        status: status_name(p.status),
        parallax_deg: p.parallax_deg,
        mean_reprojection_error_px: mean_error(p),
    }))
}

fn ply(points: &[PointResultDto], ascii: bool) -> Vec<u8> {
    let kept: Vec<PlyPoint> = points
        .iter()
        .filter(|p| is_ok(p))
        .filter_map(|p| {
            let [x, y, z] = p.position?;
            let error = mean_error(p).unwrap_or(f64::NAN);
            Some(PlyPoint { x, y, z, error })
        })
        .collect();
    write_ply(&kept, points.len() - kept.len(), ascii)
}
