//! The versioned JSON result of an experiment.

use serde::{Deserialize, Serialize};

use super::{ExperimentSpec, Statistics, ToldNoise};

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
