//! A triangulation result as the JSON document a triangulation job stores: the bytes
//! `serde_json::to_vec` writes for the [`TriangulateResponse`] made a `serde_json::Value`
//! (every object's keys sorted, every point field there), a test pins that, with the
//! points of each method serialised in parallel (rayon) for large results. The points are
//! read through [`PointResults`], a DTO at a time.

use rayon::prelude::*;

use super::point_results::{MethodPoints, PointResults};
use super::triangulate::{PointResultDto, TriangulateResponse};
use crate::triangulation::PARALLEL_THRESHOLD;

/// Points serialised by one rayon task.
const CHUNK: usize = 2048;

/// A little more than the compact JSON of a two-view point without covariance.
const BYTES_PER_POINT: usize = 320;

/// The response as compact JSON with sorted keys.
///
/// # Errors
/// Those of `serde_json` (none for these types: every map key is a string).
pub fn to_sorted_json(response: &TriangulateResponse) -> serde_json::Result<Vec<u8>> {
    let points: usize = response.results.iter().map(|r| r.points.len()).sum();
    if points < PARALLEL_THRESHOLD {
        return serde_json::to_vec(&serde_json::to_value(response)?);
    }
    write_sorted_json(&response.methods())
}

/// The JSON document `{"results": [...]}` of `methods` with sorted keys.
///
/// # Errors
/// As [`to_sorted_json`].
pub fn write_sorted_json(methods: &[MethodPoints]) -> serde_json::Result<Vec<u8>> {
    let points: usize = methods.iter().map(|m| m.points.len()).sum();
    let mut out = Vec::with_capacity(points * BYTES_PER_POINT + 64);
    out.extend_from_slice(br#"{"results":["#);
    for (k, result) in methods.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        method_result(&mut out, result)?;
    }
    out.extend_from_slice(b"]}");
    Ok(out)
}

/// One method's result: its keys `method`, `points`, `summary` are in sorted order.
fn method_result(out: &mut Vec<u8>, result: &MethodPoints) -> serde_json::Result<()> {
    out.extend_from_slice(br#"{"method":"#);
    serde_json::to_writer(&mut *out, &serde_json::to_value(result.method)?)?;
    out.extend_from_slice(br#","points":["#);
    let count = result.points.len();
    let write = |first: usize| points(result.points, first..count.min(first + CHUNK));
    let chunks = (0..count)
        .step_by(CHUNK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(write)
        .collect::<serde_json::Result<Vec<_>>>()?;
    for (c, chunk) in chunks.iter().enumerate() {
        if c > 0 {
            out.push(b',');
        }
        out.extend_from_slice(chunk);
    }
    out.extend_from_slice(br#"],"summary":"#);
    serde_json::to_writer(&mut *out, &serde_json::to_value(result.summary)?)?;
    out.push(b'}');
    Ok(())
}

/// The points of `range`, comma-separated, without the brackets, each through a `Value`.
fn points(points: &dyn PointResults, range: std::ops::Range<usize>) -> serde_json::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(range.len() * BYTES_PER_POINT);
    for i in range.clone() {
        if i > range.start {
            out.push(b',');
        }
        let point = serde_json::to_value(PointResultDto::of(points, i))?;
        serde_json::to_writer(&mut out, &point)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::dto::method::{MethodId, StatusDto};
    use crate::api::dto::triangulate::{CertificateDto, MethodResultDto, OptimalityDto};
    use crate::triangulation::Method;

    fn point(i: usize) -> PointResultDto {
        let x = i as f64 * 0.1 + 1.0 / 3.0;
        PointResultDto {
            id: i.is_multiple_of(3).then(|| format!("p\"{i}")),
            position: (!i.is_multiple_of(7)).then_some([x, -0.0, 1e-300 * x]),
            status: StatusDto::ALL[i % StatusDto::ALL.len()],
            reprojection_errors_px: vec![Some(x), (!i.is_multiple_of(5)).then_some(x * x)],
            angular_errors_deg: vec![x, 2.0 * x, 3.0],
            depths: vec![-x, 1e17 * x],
            parallax_deg: (!i.is_multiple_of(7)).then_some(x / 7.0),
            covariance: match i % 4 {
                0 => None,
                1 => Some(None),
                _ => Some(Some([[x, 0.0, 1.0], [0.0, x, 2.0], [1.0, 2.0, x]])),
            },
            optimality: i.is_multiple_of(2).then_some(OptimalityDto {
                certificate: CertificateDto::Bisection,
                cost: x,
                gap: Some(x / 2.0),
                starts: Some(i),
                moved: Some(false),
            }),
        }
    }

    #[test]
    fn responses_are_the_bytes_of_their_value() {
        for sizes in [
            vec![3],
            vec![3 * CHUNK + 17],
            vec![PARALLEL_THRESHOLD, 0, CHUNK],
        ] {
            let methods = [Method::Midpoint, Method::L2, Method::Dlt];
            let results = sizes
                .iter()
                .zip(methods)
                .map(|(&n, method)| {
                    MethodResultDto::new(MethodId(method), (0..n).map(point).collect())
                })
                .collect();
            let response = TriangulateResponse { results };
            let value = serde_json::to_value(&response).unwrap();
            assert_eq!(
                to_sorted_json(&response).unwrap(),
                serde_json::to_vec(&value).unwrap()
            );
        }
    }
}
