//! A [`TriangulateRequest`] written as the Arrow IPC stream [`super::arrow_request`] reads
//! back into it: one row per observation, point by point, and everything else as the JSON
//! of the schema metadata, `points` giving the ids when some point has one.
//!
//! A stream holds cameras by index and pixels without uncertainties: a request with a
//! camera given by id or a `pixel_sigma` or `pixel_covariance` has no stream.

use serde_json::{Value, json};

use super::point::{CameraRef, PointDto};
use super::triangulate::TriangulateRequest;
use crate::api::error::{ApiError, internal};
use crate::io::arrow::{ObservationTable, write_observations};

/// The stream of `request`, or `None` when a stream cannot hold it (see the module
/// documentation).
///
/// # Errors
/// 500: arrow's own errors (none for a table built here).
pub fn request_to_arrow(request: &TriangulateRequest) -> Result<Option<Vec<u8>>, ApiError> {
    let Some(mut table) = observations(&request.points) else {
        return Ok(None);
    };
    let rest = TriangulateRequest {
        cameras: request.cameras.clone(),
        points: Vec::new(),
        methods: request.methods.clone(),
        options: request.options,
        name: request.name.clone(),
        labels: request.labels.clone(),
        notify: request.notify.clone(),
    };
    let mut metadata = serde_json::to_value(&rest).map_err(|e| internal("serialising", e))?;
    if let Some(object) = metadata.as_object_mut() {
        object.remove("points");
        // Without ids the point count is the largest index + 1: a point without rows at the
        // end needs the list.
        let ids = request.points.iter().any(|p| p.id.is_some())
            || request.points.iter().any(|p| p.observations.is_empty());
        if ids {
            let ids = request
                .points
                .iter()
                .map(|p| {
                    p.id.as_ref()
                        .map_or_else(|| json!({}), |id| json!({"id": id}))
                })
                .collect();
            object.insert("points".to_owned(), Value::Array(ids));
        }
    }
    table.request = Some(metadata.to_string());
    write_observations(&table)
        .map(Some)
        .map_err(|e| internal("writing an arrow stream", e))
}

/// The rows of `points`, or `None` when one of them cannot be a row.
fn observations(points: &[PointDto]) -> Option<ObservationTable> {
    let rows: usize = points.iter().map(|p| p.observations.len()).sum();
    let mut table = ObservationTable {
        request: None,
        point: Vec::with_capacity(rows),
        camera: Vec::with_capacity(rows),
        u: Vec::with_capacity(rows),
        v: Vec::with_capacity(rows),
    };
    for (index, point) in points.iter().enumerate() {
        let index = u32::try_from(index).ok()?;
        for observation in &point.observations {
            let CameraRef::Index(camera) = observation.camera else {
                return None;
            };
            if observation.pixel_sigma.is_some() || observation.pixel_covariance.is_some() {
                return None;
            }
            table.point.push(index);
            table.camera.push(u32::try_from(camera).ok()?);
            table.u.push(observation.pixel[0]);
            table.v.push(observation.pixel[1]);
        }
    }
    Some(table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::config::Limits;
    use crate::api::dto::arrow_request::request_from_arrow;

    fn request(ids: bool) -> TriangulateRequest {
        let camera = json!({"intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
                            "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                            "center": [0.0, 0.0, -5.0]});
        let points: Vec<Value> = (0..5)
            .map(|i| {
                let observations = json!([{"camera": 0, "pixel": [320.0 + f64::from(i), -0.0]},
                                          {"camera": 1, "pixel": [1e-300, 240.5]}]);
                match (ids, i % 2) {
                    (true, 0) => json!({"id": format!("p{i}"), "observations": observations}),
                    _ => json!({"observations": observations}),
                }
            })
            .collect();
        serde_json::from_value(json!({
            "cameras": [camera, camera], "points": points, "methods": ["midpoint", "l2"],
            "options": {"covariance": true, "fields": ["depths", "status"]},
            "name": "n", "labels": {"a": "b"}
        }))
        .unwrap()
    }

    #[test]
    fn a_request_reads_back_from_its_stream() {
        for ids in [false, true] {
            let request = request(ids);
            let bytes = request_to_arrow(&request).unwrap().unwrap();
            let read = request_from_arrow(&bytes, &Limits::default()).unwrap();
            assert_eq!(read, request);
            assert_eq!(
                serde_json::to_vec(&read).unwrap(),
                serde_json::to_vec(&request).unwrap()
            );
        }
    }

    #[test]
    fn camera_ids_and_pixel_uncertainties_have_no_stream() {
        let mut by_id = request(false);
        by_id.points[1].observations[0].camera = CameraRef::Id("left".to_owned());
        assert_eq!(request_to_arrow(&by_id).unwrap(), None);
        let mut sigma = request(true);
        sigma.points[4].observations[1].pixel_sigma = Some(0.5);
        assert_eq!(request_to_arrow(&sigma).unwrap(), None);
    }
}
