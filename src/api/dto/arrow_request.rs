//! A triangulation request as an Arrow IPC stream ([`crate::io::arrow`]): the observations
//! table and the JSON of everything else in its metadata, converted into the
//! [`TriangulateRequest`] the JSON body gives.
//!
//! Errors: a stream that does not decode is a 400; a column missing, unknown or mistyped a
//! 422 at `/observations`; a value a 422 at `/observations/<row>/<column>`; the metadata's
//! JSON is checked as a JSON body is, its pointers into that JSON.

use serde_json::Value;

use super::point::{CameraRef, ObservationDto, PointDto};
use super::triangulate::TriangulateRequest;
use crate::api::config::Limits;
use crate::api::error::{ApiError, InvalidKind};
use crate::api::extract::parse;
use crate::io::arrow::{ArrowReadError, ObservationTable, REQUEST_KEY, read_observations};

/// The request of an Arrow IPC stream.
///
/// # Errors
/// See the module documentation.
pub fn request_from_arrow(bytes: &[u8], limits: &Limits) -> Result<TriangulateRequest, ApiError> {
    let table = read_observations(bytes).map_err(arrow_error)?;
    let json = table.request.as_deref().ok_or_else(|| {
        ApiError::invalid(
            InvalidKind::Schema,
            "",
            format!(
                "the schema metadata has no '{REQUEST_KEY}': give the request's JSON \
                 (cameras, methods, options) there"
            ),
        )
    })?;
    let (mut request, ids) = metadata_request(json)?;
    request.points = points(&table, ids, request.cameras.len(), limits)?;
    Ok(request)
}

/// An error of the observations table as a problem.
fn arrow_error(error: ArrowReadError) -> ApiError {
    match error {
        ArrowReadError::Malformed(cause) => ApiError::MalformedArrow(cause),
        ArrowReadError::Column { .. } => {
            ApiError::invalid(InvalidKind::Schema, "/observations", error)
        }
        ArrowReadError::Value { column, row, .. } => ApiError::invalid(
            InvalidKind::Observation,
            format!("/observations/{row}/{column}"),
            error,
        ),
    }
}

/// The ids the metadata's `points` give, one per point (`None`: the point has no id).
type PointIds = Vec<Option<String>>;

/// The request of the metadata's JSON (its `points` empty) and the point ids it gives.
fn metadata_request(json: &str) -> Result<(TriangulateRequest, Option<PointIds>), ApiError> {
    let mut value: Value = serde_json::from_str(json)
        .map_err(|e| ApiError::MalformedJson(format!("{REQUEST_KEY}: {e}")))?;
    let Some(object) = value.as_object_mut() else {
        return Err(ApiError::invalid(
            InvalidKind::Schema,
            "",
            format!("{REQUEST_KEY}: must be a JSON object"),
        ));
    };
    let ids = object.remove("points").map(point_ids).transpose()?;
    object.insert("points".to_owned(), Value::Array(Vec::new()));
    let bytes = serde_json::to_vec(&value).map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    Ok((parse(&bytes)?, ids))
}

/// The ids of `points`: a list of objects with at most an `id` each.
fn point_ids(points: Value) -> Result<PointIds, ApiError> {
    let bad = |pointer: String, reason: &str| {
        ApiError::invalid(InvalidKind::Schema, pointer, reason.to_owned())
    };
    let Value::Array(points) = points else {
        return Err(bad(
            "/points".to_owned(),
            "must be a list of points with ids only",
        ));
    };
    points
        .into_iter()
        .enumerate()
        .map(|(i, point)| {
            let Value::Object(mut fields) = point else {
                return Err(bad(format!("/points/{i}"), "must be an object with an id"));
            };
            let id = match fields.remove("id") {
                None | Some(Value::Null) => None,
                Some(Value::String(id)) => Some(id),
                Some(_) => return Err(bad(format!("/points/{i}/id"), "must be a string")),
            };
            if let Some(key) = fields.keys().next() {
                let reason = if key == "observations" {
                    "the observations of an arrow request are its table's rows".to_owned()
                } else {
                    format!("unknown field `{key}`, expected `id`")
                };
                return Err(ApiError::invalid(
                    InvalidKind::Schema,
                    format!("/points/{i}/{key}"),
                    reason,
                ));
            }
            Ok(id)
        })
        .collect()
}

/// The points of the table's rows: as many as `ids` when given, else up to the largest
/// point index.
fn points(
    table: &ObservationTable,
    ids: Option<PointIds>,
    cameras: usize,
    limits: &Limits,
) -> Result<Vec<PointDto>, ApiError> {
    let at = |row: usize, column: &str, reason: String| {
        ApiError::invalid(
            InvalidKind::Observation,
            format!("/observations/{row}/{column}"),
            format!("column '{column}', row {row}: {reason}"),
        )
    };
    if let Some(row) = table.camera.iter().position(|&c| c as usize >= cameras) {
        return Err(at(
            row,
            "camera",
            format!(
                "camera index {} out of range (there are {cameras} cameras)",
                table.camera[row]
            ),
        ));
    }
    let groups = table.groups().map_err(arrow_error)?;
    let (count, bound) = match &ids {
        Some(ids) => (ids.len(), ids.len()),
        None => (
            groups
                .iter()
                .map(|(p, _)| *p as usize + 1)
                .max()
                .unwrap_or(0),
            limits.max_points,
        ),
    };
    if let Some((point, rows)) = groups.iter().find(|(p, _)| *p as usize >= bound) {
        let reason = match &ids {
            Some(ids) => format!(
                "point index {point} out of range (the metadata gives {} point ids)",
                ids.len()
            ),
            None => format!(
                "point index {point} exceeds the limit of {} points",
                limits.max_points
            ),
        };
        return Err(at(rows.start, "point", reason));
    }
    let mut ids = ids.unwrap_or_default().into_iter();
    let mut points: Vec<PointDto> = (0..count)
        .map(|_| PointDto {
            id: ids.next().flatten(),
            observations: Vec::new(),
        })
        .collect();
    for (point, rows) in groups {
        points[point as usize].observations = rows
            .map(|row| ObservationDto {
                camera: CameraRef::Index(table.camera[row] as usize),
                pixel: [table.u[row], table.v[row]],
                pixel_sigma: None,
                pixel_covariance: None,
            })
            .collect();
    }
    Ok(points)
}
