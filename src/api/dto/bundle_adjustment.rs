//! `options.bundle_adjustment` of `POST /v1/reconstructions` and its validation into
//! [`crate::sfm::AdjustmentSettings`], every error a 422 with the field's JSON pointer.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::error::{ApiError, InvalidKind};
use crate::sfm::AdjustmentSettings;
use crate::sfm::bundle_adjustment::Loss;

/// Largest accepted `options.bundle_adjustment.max_iterations` (keeps a job's cost bounded).
pub const MAX_BUNDLE_ADJUSTMENT_ITERATIONS: usize = 1000;

/// The robust loss on each observation's squared reprojection error `s` (px^2), scale `c`
/// = `loss_scale_px`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LossDto {
    /// `s`: plain least squares.
    #[default]
    Squared,
    /// `s` up to `c^2`, `2 c sqrt(s) - c^2` beyond.
    Huber,
    /// `c^2 ln(1 + s / c^2)`.
    Cauchy,
}

/// Bundle adjustment of the estimated cameras and each method's points, started from them
/// (Levenberg-Marquardt on the reprojection errors in the pinhole image, points eliminated
/// by the Schur complement). Gauge: camera 0's pose and the distance between the centres of
/// cameras 0 and 1 stay as estimated. Every field is optional with the stated default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"loss": "huber", "loss_scale_px": 2.0, "refine_intrinsics": false, "max_iterations": 50, "covariance": true}))]
pub struct BundleAdjustmentOptionsDto {
    /// Default `squared`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<LossDto>,
    /// The robust loss's scale `c`, pixels, positive; with `huber` or `cauchy` only.
    /// Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_scale_px: Option<f64>,
    /// Refine each camera's focal length(s) and principal point too. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine_intrinsics: Option<bool>,
    /// Linear solves at most, 1 to 1000. Default 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 1000)]
    pub max_iterations: Option<usize>,
    /// Also each refined point's first-order 3x3 marginal covariance (the inverse of the
    /// Schur-reduced information at the solution, in the adjustment's gauge), in
    /// `adjustment.points[].covariance`. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<bool>,
    /// The pixel noise the covariances assume, the standard deviation of each pixel
    /// coordinate, positive; with `covariance: true` only. Default: estimated from the
    /// final cost as `sqrt(cost / (residuals - parameters))`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0)]
    pub pixel_sigma_px: Option<f64>,
}

impl BundleAdjustmentOptionsDto {
    /// The validated settings; errors point at `{base}/<field>`.
    pub fn to_settings(&self, base: &str) -> Result<AdjustmentSettings, ApiError> {
        let bad = |field: &str, reason: String| {
            ApiError::invalid(InvalidKind::Schema, format!("{base}/{field}"), reason)
        };
        let defaults = AdjustmentSettings::default();
        let loss = match self.loss.unwrap_or_default() {
            LossDto::Squared => Loss::Squared,
            LossDto::Huber => Loss::Huber,
            LossDto::Cauchy => Loss::Cauchy,
        };
        let loss_scale_px = match (loss, self.loss_scale_px) {
            (Loss::Squared, Some(_)) => {
                return Err(bad(
                    "loss_scale_px",
                    "only used with loss huber or cauchy, not squared".to_owned(),
                ));
            }
            (_, Some(scale)) if !(scale.is_finite() && scale > 0.0) => {
                return Err(bad(
                    "loss_scale_px",
                    format!("must be a positive number of pixels, got {scale}"),
                ));
            }
            (_, scale) => scale.unwrap_or(defaults.loss_scale_px),
        };
        let max_iterations = self.max_iterations.unwrap_or(defaults.max_iterations);
        if !(1..=MAX_BUNDLE_ADJUSTMENT_ITERATIONS).contains(&max_iterations) {
            return Err(bad(
                "max_iterations",
                format!(
                    "must be between 1 and {MAX_BUNDLE_ADJUSTMENT_ITERATIONS}, got {max_iterations}"
                ),
            ));
        }
        let covariance = self.covariance.unwrap_or(defaults.covariance);
        let pixel_sigma_px = match (covariance, self.pixel_sigma_px) {
            (false, Some(_)) => {
                return Err(bad(
                    "pixel_sigma_px",
                    "only used with covariance: true".to_owned(),
                ));
            }
            (_, Some(sigma)) if !(sigma.is_finite() && sigma > 0.0) => {
                return Err(bad(
                    "pixel_sigma_px",
                    format!("must be a positive number of pixels, got {sigma}"),
                ));
            }
            (_, sigma) => sigma,
        };
        Ok(AdjustmentSettings {
            loss,
            loss_scale_px,
            refine_intrinsics: self.refine_intrinsics.unwrap_or(defaults.refine_intrinsics),
            max_iterations,
            covariance,
            pixel_sigma_px,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pointer_of(dto: BundleAdjustmentOptionsDto) -> String {
        match dto.to_settings("/options/bundle_adjustment") {
            Err(ApiError::Invalid { pointer, .. }) => pointer,
            other => panic!("expected a 422, got {other:?}"),
        }
    }

    #[test]
    fn defaults_are_least_squares_with_fixed_intrinsics() {
        let settings = BundleAdjustmentOptionsDto::default()
            .to_settings("/options/bundle_adjustment")
            .unwrap();
        assert_eq!(settings, AdjustmentSettings::default());
        assert_eq!(settings.loss, Loss::Squared);
        assert!(!settings.refine_intrinsics);
    }

    #[test]
    fn each_bad_field_is_named_by_its_pointer() {
        let cases = [
            (
                BundleAdjustmentOptionsDto {
                    loss_scale_px: Some(2.0),
                    ..Default::default()
                },
                "/options/bundle_adjustment/loss_scale_px",
            ),
            (
                BundleAdjustmentOptionsDto {
                    loss: Some(LossDto::Huber),
                    loss_scale_px: Some(0.0),
                    ..Default::default()
                },
                "/options/bundle_adjustment/loss_scale_px",
            ),
            (
                BundleAdjustmentOptionsDto {
                    max_iterations: Some(0),
                    ..Default::default()
                },
                "/options/bundle_adjustment/max_iterations",
            ),
            (
                BundleAdjustmentOptionsDto {
                    max_iterations: Some(MAX_BUNDLE_ADJUSTMENT_ITERATIONS + 1),
                    ..Default::default()
                },
                "/options/bundle_adjustment/max_iterations",
            ),
        ];
        for (dto, pointer) in cases {
            assert_eq!(pointer_of(dto), pointer);
        }
    }
}
