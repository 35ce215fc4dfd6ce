use serde::{Deserialize, Serialize};

use super::BundleAdjustmentError;

/// The robust loss `rho(s)` applied to each observation's squared reprojection error `s`
/// (px^2), with the scale `c` = [`BundleAdjustmentOptions::loss_scale_px`]:
///
/// - `squared`: `rho(s) = s` (plain least squares, `c` unused);
/// - `huber`: `rho(s) = s` for `s <= c^2`, `2 c sqrt(s) - c^2` beyond;
/// - `cauchy`: `rho(s) = c^2 ln(1 + s / c^2)`.
///
/// Each is `c^2 rho_1(s / c^2)` with `rho_1` the loss of unit scale, as in Ceres and in
/// scipy's `least_squares` (whose `f_scale` is `c`), and `rho(s) ~ s` for `s << c^2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    #[default]
    Squared,
    Huber,
    Cauchy,
}

/// Which intrinsics of one camera are free: the focal length(s) and the principal point.
/// Skew and lens distortion stay fixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RefinedIntrinsics {
    /// `fx` and `fy` (one `f` for the models with a single focal length).
    pub focal: bool,
    /// `cx` and `cy`.
    pub principal_point: bool,
}

impl RefinedIntrinsics {
    /// Focal length and principal point.
    pub const ALL: Self = Self {
        focal: true,
        principal_point: true,
    };

    pub fn any(&self) -> bool {
        self.focal || self.principal_point
    }
}

/// Which cameras' intrinsics are refined; each camera keeps its own (they are never shared).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntrinsicsRefinement {
    /// Every camera's intrinsics stay as given.
    #[default]
    Fixed,
    /// The same parameters are free in every camera.
    All(RefinedIntrinsics),
    /// One entry per camera, in the problem's camera order.
    PerCamera(Vec<RefinedIntrinsics>),
}

impl IntrinsicsRefinement {
    /// What is free in camera `camera`.
    pub fn of(&self, camera: usize) -> RefinedIntrinsics {
        match self {
            Self::Fixed => RefinedIntrinsics::default(),
            Self::All(refined) => *refined,
            Self::PerCamera(per_camera) => per_camera.get(camera).copied().unwrap_or_default(),
        }
    }
}

/// Options of [`super::adjust`].
///
/// The iteration stops at the first of (see [`super::Termination`]):
/// - `converged_cost`: an accepted step lowered the cost by less than
///   `function_tolerance * cost`, or a rejected step changed it by less than that while the
///   model predicted a decrease below it too (MINPACK's `ftol`), or the cost is below
///   `absolute_cost_tolerance`;
/// - `converged_step`: a step (accepted or not) satisfies
///   `|h| <= step_tolerance * (|x| + step_tolerance)`, `x` the camera centres, the points and
///   the free intrinsics;
/// - `converged_gradient`: the largest cosine between the (weighted) residual vector and a
///   column of the Jacobian is at most `gradient_tolerance` (MINPACK's `gtol`);
/// - `max_iterations` iterations (each one linear solve, accepted or not);
/// - `no_progress`: the damping exceeded `max_damping` without an acceptable step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BundleAdjustmentOptions {
    pub loss: Loss,
    /// The robust loss's scale `c` in pixels (unused by [`Loss::Squared`]).
    pub loss_scale_px: f64,
    pub refine_intrinsics: IntrinsicsRefinement,
    pub max_iterations: usize,
    pub function_tolerance: f64,
    pub step_tolerance: f64,
    pub gradient_tolerance: f64,
    /// A cost (px^2) this small counts as converged: the noise-free optimum in rounding.
    pub absolute_cost_tolerance: f64,
    /// The first damping `lambda`, relative to the diagonal of `J^T J` (Marquardt's scaling).
    pub initial_damping: f64,
    /// The largest damping before the adjustment stops with `no_progress`.
    pub max_damping: f64,
}

impl Default for BundleAdjustmentOptions {
    fn default() -> Self {
        Self {
            loss: Loss::Squared,
            loss_scale_px: 1.0,
            refine_intrinsics: IntrinsicsRefinement::Fixed,
            max_iterations: 100,
            function_tolerance: 1e-12,
            step_tolerance: 1e-12,
            gradient_tolerance: 1e-12,
            absolute_cost_tolerance: 1e-24,
            initial_damping: 1e-4,
            max_damping: 1e16,
        }
    }
}

impl BundleAdjustmentOptions {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`BundleAdjustmentError::InvalidOption`] naming the first field out of range.
    pub fn check(&self) -> Result<(), BundleAdjustmentError> {
        let invalid = |field, reason| Err(BundleAdjustmentError::InvalidOption { field, reason });
        if !(self.loss_scale_px.is_finite() && self.loss_scale_px > 0.0) {
            return invalid("loss_scale_px", "must be a positive number of pixels");
        }
        if self.max_iterations == 0 {
            return invalid("max_iterations", "must be at least 1");
        }
        let non_negative = [
            ("function_tolerance", self.function_tolerance),
            ("step_tolerance", self.step_tolerance),
            ("gradient_tolerance", self.gradient_tolerance),
            ("absolute_cost_tolerance", self.absolute_cost_tolerance),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return invalid(field, "must be a finite number >= 0");
            }
        }
        if !(self.initial_damping.is_finite() && self.initial_damping > 0.0) {
            return invalid("initial_damping", "must be a positive number");
        }
        if !(self.max_damping.is_finite() && self.max_damping > self.initial_damping) {
            return invalid("max_damping", "must be finite and above initial_damping");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_field_is_named() {
        BundleAdjustmentOptions::default().check().unwrap();
        let cases: [(BundleAdjustmentOptions, &str); 5] = [
            (
                BundleAdjustmentOptions {
                    loss_scale_px: 0.0,
                    ..Default::default()
                },
                "loss_scale_px",
            ),
            (
                BundleAdjustmentOptions {
                    max_iterations: 0,
                    ..Default::default()
                },
                "max_iterations",
            ),
            (
                BundleAdjustmentOptions {
                    step_tolerance: f64::NAN,
                    ..Default::default()
                },
                "step_tolerance",
            ),
            (
                BundleAdjustmentOptions {
                    initial_damping: -1.0,
                    ..Default::default()
                },
                "initial_damping",
            ),
            (
                BundleAdjustmentOptions {
                    max_damping: 1e-9,
                    ..Default::default()
                },
                "max_damping",
            ),
        ];
        for (options, field) in cases {
            let error = options.check().unwrap_err();
            assert!(
                matches!(error, BundleAdjustmentError::InvalidOption { field: f, .. } if f == field),
                "{error}"
            );
            assert!(error.to_string().starts_with(&format!("options.{field}: ")));
        }
    }
}
