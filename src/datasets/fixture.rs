//! Small test pairs cut from a dataset: downscaled grey images with their cameras.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::DatasetError;
use super::format::ViewRecord;
use crate::geometry::Intrinsics;

/// `pair.json` of a test pair: where it came from and the cameras of the small images.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairFixture {
    /// Source images and cameras.
    pub source: String,
    /// Box-downscale factor from the source images.
    pub downscale: usize,
    /// Size `[width, height]` of the small images.
    pub image_size: [usize; 2],
    /// Image file (next to `pair.json`) and camera of each view, in the small image's pixels.
    pub views: Vec<FixtureView>,
}

/// One image of a test pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixtureView {
    /// File name next to `pair.json`.
    pub image: String,
    /// The camera of the small image.
    pub camera: ViewRecord,
}

/// Intrinsics of an image box-downscaled by `factor`.
///
/// # Method
/// Small pixel `u_s` and full pixel `u` are related by `u = s u_s + (s - 1) / 2`
/// (pixel centres at integers), so `K_s = diag(1/s, 1/s, 1) (K - (s - 1)/2 [e1 + e2] e3^T)`:
/// `f_s = f / s`, `skew_s = skew / s`, `c_s = (c - (s - 1) / 2) / s`.
pub fn downscaled_intrinsics(intrinsics: &Intrinsics, factor: usize) -> Intrinsics {
    let s = factor as f64;
    let shift = (s - 1.0) / 2.0;
    Intrinsics {
        fx: intrinsics.fx / s,
        fy: intrinsics.fy / s,
        cx: (intrinsics.cx - shift) / s,
        cy: (intrinsics.cy - shift) / s,
        skew: intrinsics.skew / s,
    }
}

/// Reads a test pair's `pair.json`.
///
/// # Errors
/// [`DatasetError::Io`] or [`DatasetError::Invalid`].
pub fn read_pair_fixture(dir: &Path) -> Result<PairFixture, DatasetError> {
    let path = dir.join("pair.json");
    let text = std::fs::read_to_string(&path).map_err(|e| DatasetError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| DatasetError::Invalid {
        dataset: path.display().to_string(),
        field: "/".into(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Pose};
    use nalgebra::Vector3;

    /// Projecting with the small intrinsics equals projecting at full resolution and
    /// mapping the pixel to the small image, `u_s = (u - (s - 1) / 2) / s`.
    #[test]
    fn downscaled_intrinsics_project_to_the_small_image() {
        let full = Intrinsics {
            skew: 1.5,
            ..Intrinsics::new(2759.48, 2764.16, 1520.69, 1006.81)
        };
        let point = Vector3::new(0.3, -0.2, 4.0);
        for s in [1usize, 2, 3, 4] {
            let big = Camera::new(full, Pose::identity()).unwrap();
            let small = Camera::new(downscaled_intrinsics(&full, s), Pose::identity()).unwrap();
            let (u, us) = (big.project(&point).unwrap(), small.project(&point).unwrap());
            let shift = (s as f64 - 1.0) / 2.0;
            assert!((us.x - (u.x - shift) / s as f64).abs() < 1e-9);
            assert!((us.y - (u.y - shift) / s as f64).abs() < 1e-9);
        }
    }
}
