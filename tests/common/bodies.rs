//! Request bodies built from exactly known scenes.

use serde_json::{Value, json};

pub const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Camera `i` of a stereo rig: identity rotation, centre `(i, 0, -5)`, 300 px focal length.
pub fn camera(i: usize) -> Value {
    json!({
        "id": format!("cam{i}"),
        "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
        "rotation": IDENTITY,
        "center": [i as f64, 0.0, -5.0]
    })
}

/// The world point of index `i`: a deterministic spread in front of both cameras.
pub fn point(i: usize) -> [f64; 3] {
    let t = i as f64;
    [
        ((t * 0.37) % 2.0) - 1.0,
        ((t * 0.53) % 1.5) - 0.75,
        (t * 0.11) % 3.0,
    ]
}

/// The exact pixel of `point` in camera `camera` (identity rotation, centre (camera, 0, -5)).
pub fn pixel(camera: usize, point: [f64; 3]) -> [f64; 2] {
    let (x, y, z) = (point[0] - camera as f64, point[1], point[2] + 5.0);
    [300.0 * x / z + 320.0, 300.0 * y / z + 240.0]
}

/// A two-view request with `n` exact points, observed by index in view 0 and by id in view 1.
pub fn two_view_request(n: usize) -> Value {
    let points: Vec<Value> = (0..n)
        .map(|i| {
            let p = point(i);
            json!({"id": format!("p{i}"), "observations": [
                {"camera": 0, "pixel": pixel(0, p)},
                {"camera": "cam1", "pixel": pixel(1, p)},
            ]})
        })
        .collect();
    json!({"cameras": [camera(0), camera(1)], "points": points, "methods": ["midpoint"]})
}
