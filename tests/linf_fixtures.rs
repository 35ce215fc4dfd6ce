//! `linf` against an independent global reference: scripts/linf_fixtures.py brackets the
//! least largest reprojection error of 1000 random scenes (2 to 10 views, 0.1 to 10 px of
//! noise, some with the point near a camera's principal plane) by bisection over
//! second-order-cone programs solved by Clarabel's Python package. trilab's value must
//! lie within 1e-7 relative of the reference where the reference's bracket is within
//! 1e-9, and never above its upper bound or below its lower bound by more elsewhere.

use nalgebra::{Vector2, Vector3};
use serde::Deserialize;
use trilab::geometry::{Camera, Intrinsics, Pose, rotation};
use trilab::triangulation::{
    Certificate, Method, Status, TriangulationOptions, View, triangulate_point,
};

#[derive(Deserialize)]
struct Fixture {
    tolerance: f64,
    principal_point: [f64; 2],
    scenes: Vec<Scene>,
}

#[derive(Deserialize)]
struct Scene {
    /// fx fy rotation_vector(3) centre(3) pixel(2) per view.
    cameras: Vec<[f64; 10]>,
    value: f64,
    lower: f64,
}

#[test]
fn linf_matches_the_conic_bisection_reference() {
    let text = std::fs::read_to_string("tests/fixtures/linf/scenes.json").unwrap();
    let fixture: Fixture = serde_json::from_str(&text).unwrap();
    assert_eq!(fixture.scenes.len(), 1000);
    let [cx, cy] = fixture.principal_point;
    let options = TriangulationOptions::default();
    let (mut tight, mut worst, mut bisections) = (0, 0.0f64, 0);
    for (index, scene) in fixture.scenes.iter().enumerate() {
        let cameras: Vec<Camera> = scene
            .cameras
            .iter()
            .map(|c| {
                let r = rotation::exp(&Vector3::new(c[2], c[3], c[4]));
                let k = Intrinsics {
                    fx: c[0],
                    fy: c[1],
                    cx,
                    cy,
                    skew: 0.0,
                };
                Camera::new(k, Pose::from_center(r, Vector3::new(c[5], c[6], c[7]))).unwrap()
            })
            .collect();
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&scene.cameras)
            .map(|(camera, c)| View::new(camera, Vector2::new(c[8], c[9])))
            .collect();
        let result = triangulate_point(Method::Linf, &views, &options).unwrap();
        assert_eq!(result.status, Status::Ok, "scene {index}: {result:?}");
        let optimality = result.optimality.unwrap();
        bisections += usize::from(optimality.certificate == Certificate::Bisection);
        let point = result.position.unwrap();
        let value = cameras
            .iter()
            .zip(&views)
            .map(|(camera, view)| (camera.project(&point).unwrap() - view.pixel).norm())
            .fold(0.0, f64::max);
        assert!(
            (optimality.cost - value).abs() <= 1e-9 * value,
            "scene {index}"
        );
        assert!(
            value <= scene.value * (1.0 + 1e-7) && value >= scene.lower * (1.0 - 1e-7),
            "scene {index}: {value} outside the reference's [{}, {}]",
            scene.lower,
            scene.value
        );
        if scene.value - scene.lower <= fixture.tolerance * scene.value {
            tight += 1;
            worst = worst.max((value - scene.value).abs() / scene.value);
        }
    }
    println!(
        "linf vs the conic reference: {tight} tight references, largest relative deviation \
         {worst:.2e}; {bisections} of 1000 points needed the bisection"
    );
    assert!(
        tight >= 950,
        "only {tight} references closed to their tolerance"
    );
}
