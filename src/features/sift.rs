//! SIFT keypoints and descriptors (kornia-imgproc's pure-Rust SIFT), in full-resolution pixels.

use kornia_imgproc::features::{
    DESCR_LEN, FirstOctave, SiftConfig, SiftWorkspace, sift_detect_and_compute,
};

use super::FeatureError;

/// Length of a SIFT descriptor (4 x 4 cells x 8 orientations).
pub const DESCRIPTOR_LEN: usize = DESCR_LEN;
use super::image::{GrayImage, full_resolution_coordinate};

/// How features are extracted from one image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiftOptions {
    /// Integer box-downscale factor applied before detection (1 = full resolution).
    pub downscale: usize,
    /// Upsample the (downscaled) image 2x before building the pyramid, as Lowe, OpenCV
    /// and COLMAP do by default.
    pub upsample_first_octave: bool,
    /// Contrast threshold of the detector (OpenCV's default 0.04).
    pub contrast_threshold: f64,
    /// Edge (principal-curvature ratio) threshold of the detector (OpenCV's default 10).
    pub edge_threshold: f64,
}

impl Default for SiftOptions {
    fn default() -> Self {
        Self {
            downscale: 1,
            upsample_first_octave: true,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
        }
    }
}

/// Keypoints of one image with their 128-D descriptors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Features {
    /// Keypoint positions `[u, v]` in full-resolution pixels (pixel (0, 0) is the centre
    /// of the top-left pixel).
    pub positions: Vec<[f64; 2]>,
    /// Keypoint scale (SIFT "size", the neighbourhood diameter) in full-resolution pixels.
    pub sizes: Vec<f64>,
    /// Row-major `positions.len() x 128` descriptors.
    pub descriptors: Vec<f32>,
}

impl Features {
    /// Number of keypoints.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no keypoint.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Descriptor of keypoint `i`.
    pub fn descriptor(&self, i: usize) -> &[f32] {
        &self.descriptors[i * DESCR_LEN..(i + 1) * DESCR_LEN]
    }
}

/// Detects and describes SIFT keypoints, returning full-resolution pixel positions.
///
/// # Method
/// Lowe's SIFT (difference-of-Gaussians extrema, sub-pixel refinement, orientation
/// histograms, 4 x 4 x 8 gradient descriptors) as implemented, bit-compatible with
/// OpenCV, by kornia-imgproc. Coordinates are mapped back to the input frame in two steps:
/// 1. the 2x upsampled first octave is a bilinear resize with half-pixel centres, so an
///    upsampled coordinate `x_up` sits at `x_up / 2 - 1/4` of its input; kornia (like
///    OpenCV) reports `x_up / 2`, and `1/4` is subtracted here;
/// 2. a box downscale by `s` maps back by `u_full = s u + (s - 1) / 2`.
///
/// # Reference
/// Lowe, "Distinctive image features from scale-invariant keypoints", IJCV 2004.
///
/// # Errors
/// [`FeatureError::InvalidDownscale`] or [`FeatureError::Sift`] for a bad configuration.
pub fn extract_sift(image: &GrayImage, options: &SiftOptions) -> Result<Features, FeatureError> {
    let small = image.downscaled(options.downscale)?;
    let config = SiftConfig {
        contrast_threshold: options.contrast_threshold,
        edge_threshold: options.edge_threshold,
        ..SiftConfig::default()
    };
    let (first_octave, upsample_offset) = if options.upsample_first_octave {
        (FirstOctave::Double, 0.25)
    } else {
        (FirstOctave::Native, 0.0)
    };
    let mut workspace = SiftWorkspace::new();
    let found = sift_detect_and_compute(
        &mut workspace,
        &small.pixels,
        small.width,
        small.height,
        &config,
        first_octave,
        usize::MAX,
        false,
    )
    .map_err(|e| FeatureError::Sift(e.to_string()))?;
    let s = options.downscale;
    let positions = found
        .keypoints
        .iter()
        .map(|k| {
            [
                full_resolution_coordinate(f64::from(k.x) - upsample_offset, s),
                full_resolution_coordinate(f64::from(k.y) - upsample_offset, s),
            ]
        })
        .collect();
    let sizes = found
        .keypoints
        .iter()
        .map(|k| f64::from(k.size) * s as f64)
        .collect();
    Ok(Features {
        positions,
        sizes,
        descriptors: found.descriptors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dark Gaussian blob of std `sigma` centred at `(u0, v0)` on a grey background.
    fn blob(width: usize, height: usize, u0: f64, v0: f64, sigma: f64) -> GrayImage {
        let mut pixels = Vec::with_capacity(width * height);
        for v in 0..height {
            for u in 0..width {
                let d2 = (u as f64 - u0).powi(2) + (v as f64 - v0).powi(2);
                pixels.push((200.0 - 150.0 * (-d2 / (2.0 * sigma * sigma)).exp()) as f32);
            }
        }
        GrayImage {
            width,
            height,
            pixels,
        }
    }

    /// A symmetric blob is a DoG extremum at its centre, so the keypoint nearest to it
    /// must sit on the centre up to the sub-pixel refinement's error, which for a
    /// well-sampled blob is a small fraction of a pixel (0.1 px bounds it well, far
    /// below the 0.25 px upsampling offset and the 0.5-1.5 px downscaling offsets that a
    /// wrong coordinate mapping would leave).
    #[test]
    fn a_blob_is_located_at_its_centre_in_full_resolution_pixels() {
        for (downscale, upsample_first_octave) in [(1, true), (1, false), (2, true), (3, true)] {
            // The blob keeps a 4 px std and the image a 128 x 96 size after downscaling.
            let s = downscale as f64;
            let (u0, v0) = (61.3 * s, 47.8 * s);
            let image = blob(128 * downscale, 96 * downscale, u0, v0, 4.0 * s);
            let options = SiftOptions {
                downscale,
                upsample_first_octave,
                ..SiftOptions::default()
            };
            let features = extract_sift(&image, &options).unwrap();
            let nearest = features
                .positions
                .iter()
                .map(|p| (p[0] - u0).hypot(p[1] - v0))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 0.1,
                "downscale {downscale} upsample {upsample_first_octave}: {nearest} px"
            );
        }
    }
}
