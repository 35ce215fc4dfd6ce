//! Real-data figures: mean error per subset of views (fig 12) and the distribution of the
//! run means over every subset, one box per method (figs 13, 14).

use super::boxplot;
use super::chart::{self, DrawError, ValueAxis};
use super::summary::method_groups;
use crate::experiments::{ALL_SUBSETS, ExperimentResult};

/// Mean over the runs of each subset, per method, against the subset number (fig 12).
pub fn subsets(result: &ExperimentResult, title: &str) -> Result<String, DrawError> {
    let per_subset = || {
        result
            .series
            .iter()
            .filter(|s| s.configuration != ALL_SUBSETS)
    };
    let x_max = per_subset().map(|s| s.level).fold(1.0, f64::max);
    let axis = ValueAxis::of(per_subset().filter_map(|s| s.statistics.mean));
    chart::svg((1100, 470), |root| {
        let body = chart::titled(root, title)?;
        let data = chart::with_legend(&body, &chart::method_entries(&result.methods))?;
        let mut chart = chart::axes(
            &data,
            "mean position error per subset of views (runs averaged)",
            0.0..x_max + 1.0,
            axis.range.clone(),
        )?;
        let mut mesh = chart::mesh(&mut chart);
        mesh.x_desc(result.level_label.as_str())
            .y_desc(axis.desc(&format!("mean position error ({})", result.unit)));
        axis.apply(&mut mesh, true);
        mesh.draw()?;
        chart::log_ticks(&data, &mut chart, &axis, true)?;
        for method in &result.methods {
            let points: Vec<(f64, f64)> = per_subset()
                .filter(|s| &s.method == method)
                .filter_map(|s| {
                    let mean = s.statistics.mean.filter(|m| !axis.log || *m > 0.0)?;
                    Some((s.level, axis.map(mean)))
                })
                .collect();
            chart::method_line(&mut chart, method, &points, 1, 3.0)?;
        }
        Ok(())
    })
}

/// The run means over every subset, one box per method (figs 13, 14).
pub fn summary(result: &ExperimentResult, title: &str) -> Result<String, DrawError> {
    let groups = method_groups(result, |s| s.configuration == ALL_SUBSETS);
    let runs = groups.first().map_or(0, |g| g.values.len());
    boxplot::figure(
        title,
        &format!("mean position error of each of the {runs} runs over every subset of views"),
        &groups,
        &format!("mean position error of a run ({})", result.unit),
    )
}
