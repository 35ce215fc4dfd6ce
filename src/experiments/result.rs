//! The versioned JSON result of an experiment.

use serde::{Deserialize, Serialize};

use super::{ExperimentSpec, Statistics, ToldNoise};
use crate::sfm::bundle_adjustment::BundleAdjustmentReport;
use crate::sfm::{AdjustedMethod, PointEvaluation};
use crate::triangulation::{Certificate, PointResult};

/// Appended to a method's id to name the series of its points after bundle adjustment
/// (`midpoint+ba`: the adjustment started from the mid-point points).
pub const ADJUSTED_SUFFIX: &str = "+ba";

/// The id of the series of `method`'s points after bundle adjustment.
pub fn adjusted_id(method: &str) -> String {
    format!("{method}{ADJUSTED_SUFFIX}")
}

/// Version of the result schema; bumped on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// Everything an experiment measured, with the spec (defaults filled in) that produced it.
///
/// Deterministic: the same spec gives byte-identical JSON whatever the thread count (no
/// timestamps, no timings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ExperimentResult {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The trilab version that ran it (`CARGO_PKG_VERSION`).
    pub trilab_version: String,
    /// The spec's `kind`.
    pub kind: String,
    pub seed: u64,
    /// The spec as run, with its defaults filled in.
    pub spec: ExperimentSpec,
    /// What the values measure (`position`, `distance`, `angle`).
    pub metric: String,
    /// Unit of every value (`world units`, `degrees`).
    pub unit: String,
    /// What the `level` of a series is.
    pub level_label: String,
    /// Configuration labels, in panel order.
    pub configurations: Vec<String>,
    /// Method ids, in legend order.
    pub methods: Vec<String>,
    /// One series per (configuration, level, method), in that nesting order.
    pub series: Vec<Series>,
    /// Reconstructions only: how far every run's estimated poses are from the truth, in
    /// run order (real_reconstruction: subset by subset).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub poses: Vec<RunPose>,
}

/// The values of one method at one level of one configuration, with their statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Series {
    pub configuration: String,
    pub level: f64,
    pub method: String,
    #[serde(flatten)]
    pub statistics: Statistics,
    /// The value of every trial in trial order; `null` where the method failed, so the
    /// values of two methods pair up trial by trial. For reconstructions: the mean point
    /// error of every run.
    pub values: Vec<Option<f64>>,
    /// Reconstructions only: the statistics of every run's point errors (figs 7, 10 show
    /// the mean and std of the first runs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<RunSummary>,
    /// Reconstructions, `uncertainty` series only: the noise model the method was told.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub told: Option<ToldNoise>,
    /// Reconstructions, `l2` series only: how many of its points, over every run, carry a
    /// proof of global optimality (`certified`, or `exact` for two views).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified: Option<Certified>,
}

/// The `l2` points of a run or a series that carry a proof of global optimality.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Certified {
    /// Points with an optimality record (every positioned `l2` point).
    pub points: usize,
    /// Of those, the ones `certified` or `exact`.
    pub certified: usize,
    /// `certified / points`; `null` without points.
    pub fraction: Option<f64>,
}

impl Certified {
    /// The counts of `points` of a method's results.
    pub fn of(points: &[PointResult]) -> Self {
        let records: Vec<Certificate> = points
            .iter()
            .filter_map(|p| p.optimality.map(|o| o.certificate))
            .collect();
        let certified = records
            .iter()
            .filter(|c| matches!(c, Certificate::Certified | Certificate::Exact))
            .count();
        Self::from_counts(records.len(), certified)
    }

    /// The sum of the counts of several runs.
    pub fn sum<'a>(runs: impl IntoIterator<Item = &'a Certified>) -> Self {
        let (points, certified) = runs
            .into_iter()
            .fold((0, 0), |(p, c), r| (p + r.points, c + r.certified));
        Self::from_counts(points, certified)
    }

    fn from_counts(points: usize, certified: usize) -> Self {
        Self {
            points,
            certified,
            fraction: (points > 0).then(|| certified as f64 / points as f64),
        }
    }
}

/// The point errors of one reconstruction run for one method.
///
/// A run counts as failed for a method (its value `null`) when the pipeline failed
/// (`error` says why) or the method left any point untriangulated (`failures > 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct RunSummary {
    #[serde(flatten)]
    pub statistics: Statistics,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// `l2` only: its points with a proof of global optimality.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified: Option<Certified>,
    /// Series after bundle adjustment only: what the adjustment of the run did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Object>))]
    pub adjustment: Option<BundleAdjustmentReport>,
}

/// One reconstruction run: the statistics of every method's point errors, and how far
/// the estimated poses are from the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReconstructionRun {
    /// One per method of the spec.
    pub methods: Vec<RunSummary>,
    /// With bundle adjustment: one per method of the spec, the point errors after the
    /// adjustment started from that method's points; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adjusted: Vec<RunSummary>,
    /// `None` when the pipeline failed before estimating the poses.
    pub pose_error: Option<PoseError>,
}

/// The pose quality of one reconstruction run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct RunPose {
    /// The run's configuration (the rig, or the subset of views).
    pub configuration: String,
    /// The run's 0-based index within its configuration.
    pub run: usize,
    /// `null` when the pipeline failed before estimating the poses.
    pub pose_error: Option<PoseError>,
}

/// The largest errors over cameras 1.. of an estimate, relative to camera 0 (its gauge).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PoseError {
    /// Largest angle of `R_0i_est^T R_0i_true`, degrees.
    pub rotation_error_deg: f64,
    /// Largest angle between estimated and true relative translations, degrees.
    pub translation_direction_error_deg: f64,
}

impl PoseError {
    /// The largest of every camera's errors; `None` for no camera or a non-finite error.
    pub fn worst(errors: &[crate::sfm::CameraError]) -> Option<Self> {
        let max = |f: fn(&crate::sfm::CameraError) -> f64| {
            errors
                .iter()
                .map(f)
                .try_fold(f64::NEG_INFINITY, |m, e| e.is_finite().then_some(m.max(e)))
        };
        let worst = Self {
            rotation_error_deg: max(|e| e.rotation_error_deg)?,
            translation_direction_error_deg: max(|e| e.translation_direction_error_deg)?,
        };
        worst.rotation_error_deg.is_finite().then_some(worst)
    }
}

impl RunSummary {
    /// A run that failed for the method before any of its `points` had an error.
    pub fn failed(points: usize, error: String) -> Self {
        Self {
            statistics: Statistics::of(&vec![None; points]),
            error: Some(error),
            certified: None,
            adjustment: None,
        }
    }

    /// The errors of a successful evaluation.
    pub fn evaluated(evaluation: &PointEvaluation) -> Self {
        Self {
            statistics: Statistics::of(&evaluation.errors),
            error: None,
            certified: None,
            adjustment: None,
        }
    }

    /// The run of a method after bundle adjustment: its refined points' errors and what the
    /// adjustment did, or why it or its evaluation failed.
    pub fn adjusted(points: usize, adjusted: Result<&AdjustedMethod, String>) -> Self {
        match adjusted {
            Err(error) => Self::failed(points, error),
            Ok(adjusted) => {
                let mut summary = match &adjusted.evaluation {
                    Some(evaluation) => Self::evaluated(evaluation),
                    None => Self::failed(
                        points,
                        adjusted
                            .evaluation_error
                            .clone()
                            .unwrap_or_else(|| "no evaluation".to_owned()),
                    ),
                };
                summary.adjustment = Some(adjusted.report);
                summary
            }
        }
    }

    /// The run's value in its series: the mean point error, `None` when the run failed
    /// (a pipeline error, or any point left untriangulated).
    pub fn value(&self) -> Option<f64> {
        (self.error.is_none() && self.statistics.failures == 0)
            .then_some(self.statistics.mean)
            .flatten()
    }
}

impl ReconstructionRun {
    /// Method `m`'s run after bundle adjustment (of `points` points; a failed run when the
    /// outcome holds none).
    pub fn adjusted_summary(&self, m: usize, points: usize) -> RunSummary {
        self.adjusted
            .get(m)
            .cloned()
            .unwrap_or_else(|| RunSummary::failed(points, "no bundle adjustment".to_owned()))
    }
}

impl ExperimentResult {
    /// The series of one (configuration, method), in level order.
    pub fn curve<'a>(
        &'a self,
        configuration: &'a str,
        method: &'a str,
    ) -> impl Iterator<Item = &'a Series> + 'a {
        self.series
            .iter()
            .filter(move |s| s.configuration == configuration && s.method == method)
    }

    /// The series of one (configuration, level, method), if any.
    pub fn find(&self, configuration: &str, level: f64, method: &str) -> Option<&Series> {
        self.series
            .iter()
            .find(|s| s.configuration == configuration && s.method == method && s.level == level)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sfm::CameraError;

    #[test]
    fn the_worst_pose_error_takes_each_measure_over_every_camera() {
        let error = |camera, rotation_error_deg, translation_direction_error_deg| CameraError {
            camera,
            rotation_error_deg,
            translation_direction_error_deg,
        };
        let worst = PoseError::worst(&[error(1, 0.5, 7.0), error(2, 2.0, 1.0)]).unwrap();
        assert_eq!(
            (
                worst.rotation_error_deg,
                worst.translation_direction_error_deg
            ),
            (2.0, 7.0)
        );
        assert_eq!(PoseError::worst(&[]), None);
        assert_eq!(PoseError::worst(&[error(1, f64::NAN, 1.0)]), None);
    }
}
