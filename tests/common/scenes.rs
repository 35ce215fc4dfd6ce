//! Seeded random scenes for the triangulation tests: well-conditioned camera sets looking at
//! a point, with varied baselines, depths and rotations.

use nalgebra::{Vector2, Vector3};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use trilab::geometry::{Camera, Intrinsics};

/// A random unit vector.
pub fn unit_vector(rng: &mut impl Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        );
        let n: f64 = v.norm();
        if n > 1e-6 {
            return v / n;
        }
    }
}

/// `views` cameras around a point: the point lies at depth 2 to 50 (log-uniform) from each
/// camera, the baseline spans a parallax of roughly 5 to 60 degrees, each camera looks near
/// the point with a random roll, focal lengths 300 to 1500 px.
pub fn random_scene(rng: &mut impl Rng, views: usize) -> (Vec<Camera>, Vector3<f64>) {
    random_scene_aimed(rng, views, 0.05)
}

/// [`random_scene`] with each camera aimed at a random target within `aim` times the depth
/// of the point, so that the point is imaged up to about `atan(aim)` off the optical axis.
pub fn random_scene_aimed(
    rng: &mut impl Rng,
    views: usize,
    aim: f64,
) -> (Vec<Camera>, Vector3<f64>) {
    let point = Vector3::new(
        rng.random_range(-5.0..5.0),
        rng.random_range(-5.0..5.0),
        rng.random_range(-5.0..5.0),
    );
    let depth = 2f64 * 25f64.powf(rng.random::<f64>());
    let spread = rng.random_range(0.1..1.0);
    let axis = unit_vector(rng);
    let cameras = (0..views)
        .map(|_| {
            loop {
                let direction = (axis + unit_vector(rng) * spread).normalize();
                let center = point + direction * depth * rng.random_range(0.7..1.3);
                let f = rng.random_range(300.0..1500.0);
                let k = Intrinsics {
                    fx: f,
                    fy: f * rng.random_range(0.95..1.05),
                    cx: 320.0,
                    cy: 240.0,
                    skew: 0.0,
                };
                let target = point + unit_vector(rng) * depth * aim;
                if let Ok(camera) = Camera::look_at(k, center, target, unit_vector(rng))
                    && camera.depth(&point) > 0.0
                {
                    return camera;
                }
            }
        })
        .collect();
    (cameras, point)
}

/// The exact pixels of `point`, plus isotropic Gaussian noise of `sigma` pixels.
pub fn observe(
    rng: &mut impl Rng,
    cameras: &[Camera],
    point: &Vector3<f64>,
    sigma: f64,
) -> Vec<Vector2<f64>> {
    cameras
        .iter()
        .map(|camera| {
            let noise: Vector2<f64> =
                Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng));
            camera.project(point).expect("scene cameras see the point") + noise * sigma
        })
        .collect()
}
