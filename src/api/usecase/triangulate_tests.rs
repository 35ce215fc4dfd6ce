//! The columns the use case gives, written to JSON and Arrow, against the documents built
//! from a point DTO per point ([`Prepared::points`], `PointResultDto::new`,
//! `SummaryDto::of` over the DTOs): the same bytes for every method, option and field set.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use super::{prepare, triangulate};
use crate::api::config::Limits;
use crate::api::dto::arrow_response::{response_to_arrow, write_arrow};
use crate::api::dto::fields::{FieldName, Fields};
use crate::api::dto::triangulate::{MethodResultDto, TriangulateRequest, TriangulateResponse};
use crate::api::dto::triangulate_json::write_json;
use crate::triangulation::PARALLEL_THRESHOLD;

/// Three cameras (the third with radial distortion when `distorted`), `points` points seen
/// by two or three of them, some with ids, some behind the cameras, some at infinity.
fn request(
    points: usize,
    methods: &[&str],
    covariance: bool,
    distorted: bool,
) -> TriangulateRequest {
    let mut rng = ChaCha8Rng::seed_from_u64(points as u64 + u64::from(covariance));
    let camera = |x: f64| {
        json!({"intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0},
               "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
               "center": [x, 0.0, 0.0]})
    };
    let mut cameras = vec![camera(0.0), camera(1.0), camera(-0.7)];
    if distorted {
        cameras[2] = json!({"model": "SIMPLE_RADIAL", "params": [500.0, 320.0, 240.0, -0.05],
            "width": 640, "height": 480,
            "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "center": [-0.7, 0.0, 0.0]});
    }
    let centres = [0.0, 1.0, -0.7];
    let points: Vec<Value> = (0..points)
        .map(|i| {
            let depth = if i % 97 == 5 {
                -4.0
            } else {
                rng.random_range(3.0..9.0)
            };
            let world = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                depth,
            ];
            let views = if i % 3 == 0 { 3 } else { 2 };
            let observations: Vec<Value> = (0..views)
                .map(|c| {
                    let u = 500.0 * (world[0] - centres[c]) / world[2] + 320.0;
                    let v = 500.0 * world[1] / world[2] + 240.0;
                    let noise = if i % 101 == 7 {
                        0.0
                    } else {
                        rng.random_range(-0.5..0.5)
                    };
                    if i % 89 == 11 {
                        // A point at infinity: parallel rays, no position.
                        return json!({"camera": c, "pixel": [320.0, 240.0]});
                    }
                    json!({"camera": c, "pixel": [u + noise, v - noise]})
                })
                .collect();
            if i % 4 == 1 {
                json!({"id": format!("p\"{i}"), "observations": observations})
            } else {
                json!({"observations": observations})
            }
        })
        .collect();
    serde_json::from_value(json!({
        "cameras": cameras, "points": points, "methods": methods,
        "options": {"covariance": covariance}
    }))
    .expect("a valid request")
}

/// The response of a point DTO per point.
fn dto_response(request: &TriangulateRequest) -> TriangulateResponse {
    let prepared = prepare(request, &Limits::default()).expect("prepared");
    let n = request.points.len();
    TriangulateResponse {
        results: request
            .methods
            .iter()
            .map(|&m| MethodResultDto::new(m, prepared.points(m, 0..n).expect("points")))
            .collect(),
    }
}

#[test]
fn columns_write_the_bytes_of_the_point_dtos() {
    let field_sets = [
        Fields::ALL,
        Fields::of([FieldName::Position, FieldName::Status]),
        Fields::of([
            FieldName::Covariance,
            FieldName::Optimality,
            FieldName::Depths,
        ]),
    ];
    for (points, methods, covariance, distorted) in [
        (40, &["midpoint", "dlt"][..], false, false),
        (
            PARALLEL_THRESHOLD + 77,
            &["l2", "midpoint"][..],
            true,
            false,
        ),
        (60, &["uncertainty", "linf"][..], true, true),
        (PARALLEL_THRESHOLD * 3, &["irmp"][..], false, true),
    ] {
        let request = request(points, methods, covariance, distorted);
        let expected = dto_response(&request);
        let columns = triangulate(&request, &Limits::default(), None).expect("columns");
        let views = columns.views();
        let methods = columns.methods(&views);
        let case = format!("{points} points, {methods:?}, covariance {covariance}");
        assert_eq!(
            write_json(&methods, Fields::ALL).unwrap(),
            serde_json::to_vec(&expected).unwrap(),
            "{case}"
        );
        assert_eq!(columns.to_response(), expected, "{case}");
        for fields in field_sets {
            assert_eq!(
                write_json(&methods, fields).unwrap(),
                write_json(&expected.methods(), fields).unwrap(),
                "{case}, {fields:?}"
            );
            assert_eq!(
                write_arrow(&methods, fields).unwrap(),
                response_to_arrow(&expected, fields).unwrap(),
                "{case}, {fields:?}"
            );
        }
    }
}
