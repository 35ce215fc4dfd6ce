//! Epipolar primitives shared by the estimators: matched pixels of a camera pair, the
//! fundamental matrix of an essential matrix, and the Sampson errors in pixels.
//!
//! Convention: `x1^T E x0 = 0` for normalised coordinates `x = K^-1 [u, v, 1]^T`, with
//! `E = [t]x R` for the relative pose `x_cam1 = R x_cam0 + t`.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::SfmError;
use crate::geometry::{Intrinsics, sampson_residual};

/// Matched pixels of one camera pair, with their normalised coordinates (last entry 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Correspondences {
    pub intrinsics: [Intrinsics; 2],
    pub pixels: [Vec<Vector2<f64>>; 2],
    pub normalized: [Vec<Vector3<f64>>; 2],
}

impl Correspondences {
    /// Validates the intrinsics and pixels and computes the normalised coordinates.
    ///
    /// # Errors
    /// Invalid intrinsics, different pixel counts, non-finite pixels.
    pub fn new(
        intrinsics: [Intrinsics; 2],
        pixels0: Vec<Vector2<f64>>,
        pixels1: Vec<Vector2<f64>>,
    ) -> Result<Self, SfmError> {
        for (camera, k) in intrinsics.iter().enumerate() {
            k.validate()
                .map_err(|source| SfmError::InvalidIntrinsics { camera, source })?;
        }
        if pixels0.len() != pixels1.len() {
            return Err(SfmError::CorrespondenceCountMismatch {
                first: pixels0.len(),
                second: pixels1.len(),
            });
        }
        for (field, pixels) in [("pixels0", &pixels0), ("pixels1", &pixels1)] {
            if let Some(index) = pixels.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
                return Err(SfmError::NonFinitePixel { field, index });
            }
        }
        let normalized = [
            pixels0.iter().map(|p| intrinsics[0].unproject(p)).collect(),
            pixels1.iter().map(|p| intrinsics[1].unproject(p)).collect(),
        ];
        Ok(Self {
            intrinsics,
            pixels: [pixels0, pixels1],
            normalized,
        })
    }

    pub fn len(&self) -> usize {
        self.pixels[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `F = K1^-T E K0^-1`, so that `u1^T F u0 = 0` for pixels.
    pub fn fundamental(&self, essential: &Matrix3<f64>) -> Matrix3<f64> {
        self.intrinsics[1].inverse_matrix().transpose()
            * essential
            * self.intrinsics[0].inverse_matrix()
    }

    /// Sampson errors in pixels (the absolute [`sampson_residual`]) of every correspondence
    /// under `essential`.
    pub fn sampson_errors_px(&self, essential: &Matrix3<f64>) -> impl Iterator<Item = f64> + '_ {
        let f = self.fundamental(essential);
        self.pixels[0]
            .iter()
            .zip(&self.pixels[1])
            .map(move |(u0, u1)| sampson_residual(&f, *u0, *u1).abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Pose, rotation};

    #[test]
    fn sampson_error_is_zero_on_exact_pixels_and_near_the_distance_to_the_epipolar_line() {
        let k = Intrinsics::new(500.0, 520.0, 320.0, 240.0);
        let r = rotation::exp(&Vector3::new(0.05, -0.2, 0.1));
        let t = Vector3::new(1.0, 0.1, 0.2);
        let (c0, c1) = (
            Camera::new(k, Pose::identity()).unwrap(),
            Camera::new(k, Pose::new(r, t)).unwrap(),
        );
        let essential = rotation::skew(&t) * r;
        let point = Vector3::new(0.3, -0.2, 5.0);
        let (u0, u1) = (c0.project(&point).unwrap(), c1.project(&point).unwrap());
        let corr = Correspondences::new([k, k], vec![u0], vec![u1]).unwrap();
        let f = corr.fundamental(&essential);
        assert!(sampson_residual(&f, u0, u1).abs() < 1e-9);
        // Move the second pixel by 2 px along the normal of its epipolar line: the Sampson
        // error (which splits the distance over both images) is close to 2 / sqrt(1 + a).
        let line = f * Vector3::new(u0.x, u0.y, 1.0);
        let normal = Vector2::new(line.x, line.y).normalize();
        let moved = u1 + normal * 2.0;
        let error = sampson_residual(&f, u0, moved).abs();
        assert!(error > 1.0 && error < 2.0 + 1e-9, "{error}");
    }

    #[test]
    fn rejects_mismatched_and_non_finite_pixels() {
        let k = Intrinsics::new(500.0, 500.0, 0.0, 0.0);
        let p = Vector2::new(1.0, 2.0);
        assert_eq!(
            Correspondences::new([k, k], vec![p], vec![])
                .unwrap_err()
                .to_string(),
            "correspondences: 1 pixels in the first image but 0 in the second"
        );
        assert_eq!(
            Correspondences::new([k, k], vec![p], vec![Vector2::new(f64::NAN, 0.0)])
                .unwrap_err()
                .to_string(),
            "pixels1: pixel 0 is not a finite number"
        );
    }
}
