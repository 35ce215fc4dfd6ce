//! The request bodies of the API benches: two cameras one unit apart, seeded points.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use trilab::io::arrow::{ObservationTable, write_observations};

/// The Arrow body of a JSON body of [`body`]: its observations as rows, the rest as the
/// metadata's JSON.
pub fn arrow_body(json: &[u8]) -> Vec<u8> {
    let mut request: Value = serde_json::from_slice(json).expect("a body");
    let points = request["points"].take();
    let mut table = ObservationTable::default();
    for (i, point) in points.as_array().expect("points").iter().enumerate() {
        for observation in point["observations"].as_array().expect("observations") {
            table.point.push(i as u32);
            table
                .camera
                .push(observation["camera"].as_u64().expect("an index") as u32);
            table.u.push(observation["pixel"][0].as_f64().expect("u"));
            table.v.push(observation["pixel"][1].as_f64().expect("v"));
        }
    }
    request.as_object_mut().expect("an object").remove("points");
    table.request = Some(request.to_string());
    write_observations(&table).expect("a stream")
}

/// Two cameras one unit apart looking down +z at points 4 to 8 units away.
pub fn body(points: usize, seed: u64) -> Vec<u8> {
    let (f, cx, cy) = (800.0, 640.0, 480.0);
    let centers = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let cameras: Vec<Value> = centers
        .iter()
        .map(|center| {
            json!({
                "intrinsics": {"fx": f, "fy": f, "cx": cx, "cy": cy},
                "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                "center": center,
            })
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<Value> = (0..points)
        .map(|_| {
            let point = [
                rng.random_range(-1.5..2.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(4.0..8.0),
            ];
            let observations: Vec<Value> = centers
                .iter()
                .enumerate()
                .map(|(camera, center)| {
                    let z = point[2] - center[2];
                    let u = f * (point[0] - center[0]) / z + cx + rng.random_range(-0.5..0.5);
                    let v = f * (point[1] - center[1]) / z + cy + rng.random_range(-0.5..0.5);
                    json!({"camera": camera, "pixel": [u, v]})
                })
                .collect();
            json!({"observations": observations})
        })
        .collect();
    serde_json::to_vec(&json!({"cameras": cameras, "points": points, "methods": ["midpoint"]}))
        .expect("serialisable body")
}
