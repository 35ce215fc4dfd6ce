//! The body of a `POST /v1/triangulate` response, written with the points of each method
//! serialised in parallel (rayon) for large requests: the same bytes as
//! `serde_json::to_vec` of the [`TriangulateResponse`] (a test pins that), in a fraction of
//! the wall time on a multi-core machine.

use rayon::prelude::*;

use super::triangulate::{MethodResultDto, PointResultDto, TriangulateResponse};
use crate::triangulation::PARALLEL_THRESHOLD;

/// Points serialised by one rayon task.
const CHUNK: usize = 2048;

/// A little more than the compact JSON of a two-view point without covariance.
const BYTES_PER_POINT: usize = 320;

/// The response as compact JSON.
///
/// # Errors
/// Those of `serde_json` (none for these types: every map key is a string).
pub fn to_json(response: &TriangulateResponse) -> serde_json::Result<Vec<u8>> {
    let points: usize = response.results.iter().map(|r| r.points.len()).sum();
    if points < PARALLEL_THRESHOLD {
        return serde_json::to_vec(response);
    }
    let mut out = Vec::with_capacity(points * BYTES_PER_POINT);
    out.extend_from_slice(br#"{"results":["#);
    for (k, result) in response.results.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        method_result(&mut out, result)?;
    }
    out.extend_from_slice(b"]}");
    Ok(out)
}

/// One [`MethodResultDto`], field by field in declaration order (as serde derives it).
fn method_result(out: &mut Vec<u8>, result: &MethodResultDto) -> serde_json::Result<()> {
    out.extend_from_slice(br#"{"method":"#);
    serde_json::to_writer(&mut *out, &result.method)?;
    out.extend_from_slice(br#","points":["#);
    let chunks = result
        .points
        .par_chunks(CHUNK)
        .map(points)
        .collect::<serde_json::Result<Vec<_>>>()?;
    for (c, chunk) in chunks.iter().enumerate() {
        if c > 0 {
            out.push(b',');
        }
        out.extend_from_slice(chunk);
    }
    out.extend_from_slice(br#"],"summary":"#);
    serde_json::to_writer(&mut *out, &result.summary)?;
    out.push(b'}');
    Ok(())
}

/// Comma-separated points, without the brackets.
fn points(points: &[PointResultDto]) -> serde_json::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(points.len() * BYTES_PER_POINT);
    for (i, point) in points.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        serde_json::to_writer(&mut out, point)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::dto::method::{MethodId, StatusDto};
    use crate::api::dto::triangulate::SummaryDto;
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
                to_json(&response).unwrap(),
                serde_json::to_vec(&response).unwrap()
            );
        }
    }
}
