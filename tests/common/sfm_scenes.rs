//! Seeded synthetic scenes for the structure-from-motion tests: cameras around a box of
//! points, all looking at its centre, with exact or noisy pixel tracks.
#![allow(dead_code)]

use nalgebra::{Vector2, Vector3};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use trilab::geometry::{Camera, Intrinsics, Pose};
use trilab::sfm::{GroundTruth, ReconstructionInput};
use trilab::triangulation::{Method, Observation, Track};

pub struct Scene {
    pub cameras: Vec<Camera>,
    pub points: Vec<Vector3<f64>>,
    pub tracks: Vec<Track>,
}

pub fn random_unit(rng: &mut impl Rng) -> Vector3<f64> {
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

/// `cameras` cameras at distance 8 to 14 from the origin, within a cone of about 50 degrees
/// around a random axis, looking near the origin; `points` points uniform in the cube
/// [-2, 2]^3 (redrawn unless seen by
/// every camera inside its 640 x 480 image); pixels get `sigma` px of Gaussian noise.
pub fn scene(rng: &mut impl Rng, cameras: usize, points: usize, sigma: f64) -> Scene {
    let axis = random_unit(rng);
    let cams: Vec<Camera> = (0..cameras)
        .map(|_| {
            loop {
                let direction = (axis + random_unit(rng) * 0.6).normalize();
                let center = direction * rng.random_range(8.0..14.0);
                let f = rng.random_range(400.0..900.0);
                let k = Intrinsics::new(f, f * rng.random_range(0.98..1.02), 320.0, 240.0);
                let target = random_unit(rng) * 0.5;
                if let Ok(camera) = Camera::look_at(k, center, target, random_unit(rng)) {
                    return camera;
                }
            }
        })
        .collect();
    let mut pts = Vec::new();
    let mut tracks = Vec::new();
    while pts.len() < points {
        let p = Vector3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        let pixels: Option<Vec<Vector2<f64>>> = cams
            .iter()
            .map(|c| {
                c.project(&p)
                    .filter(|u| (-0.5..639.5).contains(&u.x) && (-0.5..479.5).contains(&u.y))
            })
            .collect();
        let Some(pixels) = pixels else { continue };
        let observations = pixels
            .into_iter()
            .enumerate()
            .map(|(camera, u)| Observation {
                camera,
                pixel: u + noise(rng) * sigma,
            })
            .collect();
        pts.push(p);
        tracks.push(Track { observations });
    }
    Scene {
        cameras: cams,
        points: pts,
        tracks,
    }
}

pub fn noise(rng: &mut impl Rng) -> Vector2<f64> {
    Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng))
}

impl Scene {
    pub fn input(&self, methods: Vec<Method>) -> ReconstructionInput {
        ReconstructionInput {
            intrinsics: self.cameras.iter().map(|c| *c.intrinsics()).collect(),
            tracks: self.tracks.clone(),
            methods,
            ground_truth: Some(GroundTruth {
                points: Some(self.points.clone()),
                cameras: Some(self.poses()),
            }),
        }
    }

    pub fn poses(&self) -> Vec<Pose> {
        self.cameras.iter().map(|c| *c.cam_from_world()).collect()
    }

    /// Pixels of the tracks in cameras `i` and `j`.
    pub fn pair_pixels(&self, i: usize, j: usize) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
        self.tracks
            .iter()
            .map(|t| (t.observations[i].pixel, t.observations[j].pixel))
            .unzip()
    }
}
