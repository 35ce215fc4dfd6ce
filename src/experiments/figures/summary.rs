//! Mean, median, std, min and max of the run means, grouped by statistic (figs 8, 11).

use super::chart::{self, DrawError};
use crate::experiments::{ExperimentResult, Statistics};

const STATISTICS: [&str; 5] = ["mean", "median", "std", "min", "max"];

fn values(s: &Statistics) -> Vec<Option<f64>> {
    vec![s.mean, s.median, s.std, s.min, s.max]
}

/// One group of bars per statistic, one bar (with its marker) per method.
pub fn summary(result: &ExperimentResult) -> Result<String, DrawError> {
    let stats: Vec<Vec<Option<f64>>> = result
        .methods
        .iter()
        .map(|method| {
            result
                .series
                .iter()
                .find(|s| &s.method == method)
                .map_or(vec![None; STATISTICS.len()], |s| values(&s.statistics))
        })
        .collect();
    let runs = result.series.first().map_or(0, |s| s.values.len());
    chart::grouped_bars(
        &format!(
            "statistics of the {runs} run means, {}",
            result.configurations.join(", ")
        ),
        &STATISTICS,
        &result.methods,
        &stats,
        "statistic over the runs",
        &format!("mean 3D error of a run ({})", result.unit),
    )
}
