//! The distribution of the run means of a synthetic reconstruction, one box per method
//! (figs 8, 11).

use super::boxplot::{self, Group};
use super::chart::DrawError;
use crate::experiments::ExperimentResult;

/// One box of the run means per method.
pub fn summary(result: &ExperimentResult, title: &str) -> Result<String, DrawError> {
    let groups = method_groups(result, |_| true);
    let runs = result.series.first().map_or(0, |s| s.values.len());
    boxplot::figure(
        title,
        &format!(
            "mean 3D error of each of the {runs} runs, {}",
            result.configurations.join(", ")
        ),
        &groups,
        &format!(
            "mean 3D error of a run after similarity alignment ({})",
            result.unit
        ),
    )
}

/// The values of the first series of each method (in legend order) that `keep` accepts.
pub fn method_groups<'a>(
    result: &'a ExperimentResult,
    keep: impl Fn(&crate::experiments::Series) -> bool,
) -> Vec<Group<'a>> {
    result
        .methods
        .iter()
        .filter_map(|method| {
            let series = result
                .series
                .iter()
                .find(|s| &s.method == method && keep(s))?;
            Some(Group {
                method,
                values: &series.values,
            })
        })
        .collect()
}
