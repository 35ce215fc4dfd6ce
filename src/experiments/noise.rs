//! Perturbations of cameras and pixels, as the paper's sensitivity experiments apply them.

use nalgebra::{Vector2, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::SpecError;
use crate::geometry::{Camera, Pose, rotation};

/// Noise standard deviations at noise level 1; level `L` multiplies each by `L`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSpec {
    /// Camera-centre noise per axis, world units. Default 0.01 (the paper's).
    pub position_sigma: f64,
    /// Standard deviation of the rotation angle about a uniform random axis, degrees.
    /// Default 0.1 (the paper's).
    pub rotation_sigma_deg: f64,
    /// Pixel noise per image coordinate, pixels. Default 0 (the paper adds none).
    pub pixel_sigma_px: f64,
}

impl Default for NoiseSpec {
    fn default() -> Self {
        Self::PAPER
    }
}

impl NoiseSpec {
    /// The paper's noise at level 1: 0.01 world units, 0.1 degrees, no pixel noise.
    pub const PAPER: NoiseSpec = NoiseSpec {
        position_sigma: 0.01,
        rotation_sigma_deg: 0.1,
        pixel_sigma_px: 0.0,
    };

    /// The noise at level `level`: every sigma multiplied by it.
    pub fn at_level(&self, level: f64) -> NoiseSpec {
        NoiseSpec {
            position_sigma: self.position_sigma * level,
            rotation_sigma_deg: self.rotation_sigma_deg * level,
            pixel_sigma_px: self.pixel_sigma_px * level,
        }
    }

    /// Checks every sigma is finite and non-negative; pointers relative to the noise.
    pub fn validate(&self) -> Result<(), SpecError> {
        for (field, value) in [
            ("/position_sigma", self.position_sigma),
            ("/rotation_sigma_deg", self.rotation_sigma_deg),
            ("/pixel_sigma_px", self.pixel_sigma_px),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SpecError::new(
                    field,
                    format!("must be a finite number >= 0, got {value}"),
                ));
            }
        }
        Ok(())
    }
}

/// A camera with perturbed pose: `c' = c + n`, `n ~ N(0, s_c^2 I3)`, and
/// `R' = R exp([theta a]x)` with `a` a uniform random unit axis and `theta ~ N(0, s_r^2)`.
///
/// # Method
/// `R` is `cam_from_world`; the axis is a normalised standard-normal 3-vector (uniform on
/// the sphere). The draws are made in a fixed order (axis, angle, centre) even when a
/// sigma is zero, so that position-only and rotation-only sweeps share their streams.
///
/// # Reference
/// Nasiri, Hosseini, Moradi, section "Position Error Sensitivity"; docs/experiments.md.
pub fn perturb_camera(
    camera: &Camera,
    position_sigma: f64,
    rotation_sigma_rad: f64,
    rng: &mut ChaCha8Rng,
) -> Camera {
    let axis = unit_vector(rng);
    let theta = rotation_sigma_rad * rng.sample::<f64, _>(StandardNormal);
    let offset = gaussian_vector(rng) * position_sigma;
    let rotation = camera.cam_from_world().rotation * rotation::exp(&(axis * theta));
    let center = camera.center() + offset;
    // A rotation times exp of a finite vector is a rotation: `new` cannot fail here.
    Camera::new(*camera.intrinsics(), Pose::from_center(rotation, center)).unwrap_or(*camera)
}

/// `pixel + sigma n`, `n ~ N(0, I2)`.
pub fn perturb_pixel(pixel: &Vector2<f64>, sigma: f64, rng: &mut ChaCha8Rng) -> Vector2<f64> {
    let n = Vector2::new(
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
    );
    pixel + n * sigma
}

fn gaussian_vector(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.sample(StandardNormal))
}

/// A unit vector uniform on the sphere (a normalised Gaussian vector, redrawn if tiny).
fn unit_vector(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = gaussian_vector(rng);
        let norm = v.norm();
        if norm > 1e-9 {
            return v / norm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Intrinsics;
    use rand::SeedableRng;

    #[test]
    fn perturbations_have_the_requested_spread() {
        let camera = Camera::look_at(
            Intrinsics::new(300.0, 300.0, 320.0, 240.0),
            Vector3::new(-5.0, 1.0, 0.0),
            Vector3::zeros(),
            Vector3::z(),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 20_000;
        let (sigma_c, sigma_r) = (0.05, 0.02);
        let (mut sum_c2, mut sum_r2) = (0.0, 0.0);
        for _ in 0..n {
            let p = perturb_camera(&camera, sigma_c, sigma_r, &mut rng);
            sum_c2 += (p.center() - camera.center()).norm_squared();
            let angle = rotation::angle_between(
                &camera.cam_from_world().rotation,
                &p.cam_from_world().rotation,
            );
            sum_r2 += angle * angle;
        }
        // E|n|^2 = 3 s_c^2 and E theta^2 = s_r^2; 20 000 draws give about 1 % error.
        let rms_c = (sum_c2 / (3.0 * n as f64)).sqrt();
        let rms_r = (sum_r2 / n as f64).sqrt();
        assert!((rms_c / sigma_c - 1.0).abs() < 0.03, "{rms_c}");
        assert!((rms_r / sigma_r - 1.0).abs() < 0.03, "{rms_r}");
        let same = perturb_camera(&camera, 0.0, 0.0, &mut rng);
        assert!((same.projection_matrix() - camera.projection_matrix()).norm() < 1e-12);
    }
}
