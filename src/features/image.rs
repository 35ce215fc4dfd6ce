//! Grey-level images for feature extraction: decoding and integer box downscaling.

use std::path::Path;

use super::FeatureError;

/// A grey-level image, row-major, intensities in `0..=255` as `f32`.
#[derive(Debug, Clone, PartialEq)]
pub struct GrayImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width * height` intensities, row by row.
    pub pixels: Vec<f32>,
}

impl GrayImage {
    /// Decodes a JPEG or PNG file and converts it to grey (ITU-R BT.601 luma, as `image` does).
    ///
    /// # Errors
    /// [`FeatureError::Image`] when the file cannot be read or decoded.
    pub fn open(path: &Path) -> Result<Self, FeatureError> {
        let decoded = image::open(path).map_err(|source| FeatureError::Image {
            path: path.display().to_string(),
            reason: source.to_string(),
        })?;
        let gray = decoded.to_luma8();
        let (width, height) = (gray.width() as usize, gray.height() as usize);
        let pixels = gray.into_raw().into_iter().map(f32::from).collect();
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// Mean over `factor x factor` blocks (a box filter followed by decimation).
    ///
    /// # Method
    /// Output pixel `(i, j)` is the mean of input pixels `(factor i + a, factor j + b)`,
    /// `0 <= a, b < factor`; trailing rows and columns that do not fill a block are cut.
    /// With pixel centres at integer coordinates, output pixel `(i, j)` is centred on input
    /// coordinate `(factor i + (factor - 1) / 2, factor j + (factor - 1) / 2)`, so a point
    /// `u_small` maps back to `u_full = factor u_small + (factor - 1) / 2`
    /// ([`full_resolution_coordinate`]).
    ///
    /// # Errors
    /// [`FeatureError::InvalidDownscale`] for a zero factor or one larger than the image.
    pub fn downscaled(&self, factor: usize) -> Result<Self, FeatureError> {
        if factor == 0 || factor > self.width || factor > self.height {
            return Err(FeatureError::InvalidDownscale {
                factor,
                width: self.width,
                height: self.height,
            });
        }
        if factor == 1 {
            return Ok(self.clone());
        }
        let (width, height) = (self.width / factor, self.height / factor);
        let norm = 1.0 / (factor * factor) as f32;
        let mut pixels = vec![0.0f32; width * height];
        for (i, out_row) in pixels.chunks_mut(width).enumerate() {
            for a in 0..factor {
                let row = &self.pixels[(i * factor + a) * self.width..][..width * factor];
                for (j, out) in out_row.iter_mut().enumerate() {
                    *out += row[j * factor..(j + 1) * factor].iter().sum::<f32>();
                }
            }
            out_row.iter_mut().for_each(|v| *v *= norm);
        }
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// Writes the image as an 8-bit grey PNG (rounding to the nearest level).
    ///
    /// # Errors
    /// [`FeatureError::Image`] when the file cannot be written.
    pub fn save_png(&self, path: &Path) -> Result<(), FeatureError> {
        let bytes = self
            .pixels
            .iter()
            .map(|v| v.round().clamp(0.0, 255.0) as u8)
            .collect();
        let error = |reason: String| FeatureError::Image {
            path: path.display().to_string(),
            reason,
        };
        let buffer = image::GrayImage::from_raw(self.width as u32, self.height as u32, bytes)
            .ok_or_else(|| error("buffer does not match the image size".into()))?;
        buffer.save(path).map_err(|e| error(e.to_string()))
    }
}

/// Full-resolution pixel coordinate of a coordinate in an image downscaled by `factor`
/// with [`GrayImage::downscaled`]: `factor u + (factor - 1) / 2`.
pub fn full_resolution_coordinate(small: f64, factor: usize) -> f64 {
    factor as f64 * small + (factor as f64 - 1.0) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downscaling_averages_blocks_and_maps_centres_back() {
        // A horizontal ramp u -> u: the block mean is the value at the block centre.
        let (width, height) = (12, 6);
        let pixels = (0..height)
            .flat_map(|_| (0..width).map(|u| u as f32))
            .collect();
        let image = GrayImage {
            width,
            height,
            pixels,
        };
        for factor in [2, 3, 4] {
            let small = image.downscaled(factor).unwrap();
            assert_eq!(small.width, width / factor);
            for (j, v) in small.pixels[..small.width].iter().enumerate() {
                let centre = full_resolution_coordinate(j as f64, factor);
                assert!(
                    (f64::from(*v) - centre).abs() < 1e-5,
                    "factor {factor} col {j}"
                );
            }
        }
    }

    #[test]
    fn a_zero_or_oversized_factor_is_rejected() {
        let image = GrayImage {
            width: 4,
            height: 3,
            pixels: vec![0.0; 12],
        };
        assert!(image.downscaled(0).is_err());
        let err = image.downscaled(4).unwrap_err();
        assert_eq!(
            err.to_string(),
            "downscale factor 4 does not fit a 4 x 3 image (must be 1 to the smaller side)"
        );
    }
}
