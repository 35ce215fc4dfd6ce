//! The body of a triangulation result, written with the points of each method serialised
//! in parallel (rayon) for large requests: the same bytes as `serde_json::to_vec` of the
//! [`TriangulateResponse`] (a test pins that), in a fraction of the wall time on a
//! multi-core machine. It reads the points through [`PointResults`], so a fresh
//! triangulation's columns are written without a DTO per point. With [`Fields`] other than
//! every field, each point holds its `id` (when it has one) and those fields only.

use rayon::prelude::*;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use super::fields::{FieldName, Fields};
use super::method::StatusDto;
use super::point_results::{MethodPoints, PointResults};
use super::triangulate::{OptimalityDto, TriangulateResponse};
use crate::triangulation::PARALLEL_THRESHOLD;

/// Points serialised by one rayon task.
const CHUNK: usize = 2048;

/// A little more than the compact JSON of a two-view point without covariance.
const BYTES_PER_POINT: usize = 320;

/// The response as compact JSON, its points holding `fields`.
///
/// # Errors
/// Those of `serde_json` (none for these types: every map key is a string).
pub fn to_json(response: &TriangulateResponse, fields: Fields) -> serde_json::Result<Vec<u8>> {
    let points: usize = response.results.iter().map(|r| r.points.len()).sum();
    if points < PARALLEL_THRESHOLD && fields.is_all() {
        return serde_json::to_vec(response);
    }
    write_json(&response.methods(), fields)
}

/// The JSON document `{"results": [...]}` of `methods`, its points holding `fields`.
///
/// # Errors
/// Those of `serde_json` (none for these types: every map key is a string).
pub fn write_json(methods: &[MethodPoints], fields: Fields) -> serde_json::Result<Vec<u8>> {
    let points: usize = methods.iter().map(|m| m.points.len()).sum();
    let mut out = Vec::with_capacity(points * BYTES_PER_POINT + 64);
    out.extend_from_slice(br#"{"results":["#);
    for (k, result) in methods.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        method_result(&mut out, result, fields)?;
    }
    out.extend_from_slice(b"]}");
    Ok(out)
}

/// One method's result, field by field in declaration order (as serde derives it).
fn method_result(
    out: &mut Vec<u8>,
    result: &MethodPoints,
    fields: Fields,
) -> serde_json::Result<()> {
    out.extend_from_slice(br#"{"method":"#);
    serde_json::to_writer(&mut *out, &result.method)?;
    out.extend_from_slice(br#","points":["#);
    let count = result.points.len();
    let write = |first: usize| points(result.points, first..count.min(first + CHUNK), fields);
    let starts = (0..count).step_by(CHUNK);
    let chunks = if count < PARALLEL_THRESHOLD {
        starts.map(write).collect::<serde_json::Result<Vec<_>>>()?
    } else {
        starts
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(write)
            .collect::<serde_json::Result<Vec<_>>>()?
    };
    for (c, chunk) in chunks.iter().enumerate() {
        if c > 0 {
            out.push(b',');
        }
        out.extend_from_slice(chunk);
    }
    out.extend_from_slice(br#"],"summary":"#);
    serde_json::to_writer(&mut *out, result.summary)?;
    out.push(b'}');
    Ok(())
}

/// The points of `range`, comma-separated, without the brackets.
fn points(
    points: &dyn PointResults,
    range: std::ops::Range<usize>,
    fields: Fields,
) -> serde_json::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(range.len() * BYTES_PER_POINT);
    for i in range.clone() {
        if i > range.start {
            out.push(b',');
        }
        let point = PointView::of(points, i);
        if fields.is_all() {
            serde_json::to_writer(&mut out, &point)?;
        } else {
            serde_json::to_writer(&mut out, &Projected { point, fields })?;
        }
    }
    Ok(out)
}

/// A point as [`super::triangulate::PointResultDto`] serialises: the same fields in the
/// same order, borrowed.
#[derive(Serialize)]
struct PointView<'a> {
    id: Option<&'a str>,
    position: Option<[f64; 3]>,
    status: StatusDto,
    reprojection_errors_px: &'a [Option<f64>],
    angular_errors_deg: &'a [f64],
    depths: &'a [f64],
    parallax_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    covariance: Option<Option<[[f64; 3]; 3]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    optimality: Option<OptimalityDto>,
}

impl<'a> PointView<'a> {
    fn of(points: &'a dyn PointResults, i: usize) -> Self {
        Self {
            id: points.id(i),
            position: points.position(i),
            status: points.status(i),
            reprojection_errors_px: points.reprojection_errors_px(i),
            angular_errors_deg: points.angular_errors_deg(i),
            depths: points.depths(i),
            parallax_deg: points.parallax_deg(i),
            covariance: points.covariance(i),
            optimality: points.optimality(i),
        }
    }
}

/// A point with its `id` (when it has one) and the fields of `fields` (`covariance` and
/// `optimality` where the point has them), in declaration order.
struct Projected<'a> {
    point: PointView<'a>,
    fields: Fields,
}

impl Serialize for Projected<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let (p, has) = (&self.point, |f| self.fields.contains(f));
        let mut map = serializer.serialize_map(None)?;
        if let Some(id) = &p.id {
            map.serialize_entry("id", id)?;
        }
        if has(FieldName::Position) {
            map.serialize_entry("position", &p.position)?;
        }
        if has(FieldName::Status) {
            map.serialize_entry("status", &p.status)?;
        }
        if has(FieldName::ReprojectionErrorsPx) {
            map.serialize_entry("reprojection_errors_px", &p.reprojection_errors_px)?;
        }
        if has(FieldName::AngularErrorsDeg) {
            map.serialize_entry("angular_errors_deg", &p.angular_errors_deg)?;
        }
        if has(FieldName::Depths) {
            map.serialize_entry("depths", &p.depths)?;
        }
        if has(FieldName::ParallaxDeg) {
            map.serialize_entry("parallax_deg", &p.parallax_deg)?;
        }
        if has(FieldName::Covariance)
            && let Some(covariance) = &p.covariance
        {
            map.serialize_entry("covariance", covariance)?;
        }
        if has(FieldName::Optimality)
            && let Some(optimality) = &p.optimality
        {
            map.serialize_entry("optimality", optimality)?;
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::dto::method::{MethodId, StatusDto};
    use crate::api::dto::triangulate::{MethodResultDto, PointResultDto, SummaryDto};
    use crate::triangulation::Method;

    fn point(i: usize) -> PointResultDto {
        let x = i as f64 * 0.1 + 1.0 / 3.0;
        PointResultDto {
            id: i.is_multiple_of(3).then(|| format!("p\"{i}")),
            position: (!i.is_multiple_of(7)).then_some([x, -x, 1e-300 * x]),
            status: if i.is_multiple_of(7) {
                StatusDto::Degenerate
            } else {
                StatusDto::Ok
            },
            reprojection_errors_px: vec![Some(x), (!i.is_multiple_of(5)).then_some(x * x)],
            angular_errors_deg: vec![x, 2.0 * x, 3.0],
            depths: vec![-x, 1e17 * x],
            parallax_deg: (!i.is_multiple_of(7)).then_some(x / 7.0),
            covariance: match i % 4 {
                0 => None,
                1 => Some(None),
                _ => Some(Some([[x, 0.0, 1.0], [0.0, x, 2.0], [1.0, 2.0, x]])),
            },
            optimality: None,
        }
    }

    fn method(method: Method, points: usize) -> MethodResultDto {
        let points: Vec<PointResultDto> = (0..points).map(point).collect();
        MethodResultDto {
            method: MethodId(method),
            summary: SummaryDto {
                points: points.len(),
                ok: 1,
                behind_camera: 2,
                low_parallax: 3,
                degenerate: 4,
                not_converged: 5,
                undistortion_failed: 6,
                mean_reprojection_error_px: Some(0.25),
                max_reprojection_error_px: None,
            },
            points,
        }
    }

    #[test]
    fn large_responses_are_the_bytes_serde_json_writes() {
        for methods in [
            vec![method(Method::Midpoint, 3 * CHUNK + 17)],
            vec![
                method(Method::Midpoint, PARALLEL_THRESHOLD),
                method(Method::L2, 0),
                method(Method::Dlt, CHUNK),
            ],
        ] {
            let response = TriangulateResponse { results: methods };
            assert_eq!(
                to_json(&response, Fields::ALL).unwrap(),
                serde_json::to_vec(&response).unwrap()
            );
        }
    }

    #[test]
    fn a_projection_keeps_ids_and_the_chosen_fields_of_every_point() {
        for points in [10, PARALLEL_THRESHOLD + 3] {
            let response = TriangulateResponse {
                results: vec![method(Method::Midpoint, points)],
            };
            let fields = Fields::of([FieldName::Status, FieldName::Covariance]);
            let json: serde_json::Value =
                serde_json::from_slice(&to_json(&response, fields).unwrap()).unwrap();
            let full = serde_json::to_value(&response).unwrap();
            let got = json["results"][0]["points"].as_array().unwrap();
            assert_eq!(got.len(), points);
            for (got, full) in got
                .iter()
                .zip(full["results"][0]["points"].as_array().unwrap())
            {
                let mut expected = serde_json::Map::new();
                for key in ["id", "status", "covariance"] {
                    if !full[key].is_null() || (key == "covariance" && full.get(key).is_some()) {
                        expected.insert(key.to_owned(), full[key].clone());
                    }
                }
                assert_eq!(got, &serde_json::Value::Object(expected));
            }
            assert_eq!(json["results"][0]["summary"], full["results"][0]["summary"]);
        }
    }
}
