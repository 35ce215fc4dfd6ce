//! Real-data figures: mean error per subset of views (fig 12) and the five summary
//! statistics of the run means over every subset (figs 13, 14).

use plotters::prelude::*;

use super::chart::{self, DrawError};
use crate::experiments::{ALL_SUBSETS, ExperimentResult, Statistics};

/// The statistics of figs 13 and 14, in the paper's order.
const STATISTICS: [&str; 5] = ["mean", "std", "median", "min", "max"];

fn values(s: &Statistics) -> Vec<Option<f64>> {
    vec![s.mean, s.std, s.median, s.min, s.max]
}

/// Mean over the runs of each subset, per method, against the subset number (fig 12).
pub fn subsets(result: &ExperimentResult) -> Result<String, DrawError> {
    let per_subset = || {
        result
            .series
            .iter()
            .filter(|s| s.configuration != ALL_SUBSETS)
    };
    let x_max = per_subset().map(|s| s.level).fold(1.0, f64::max);
    let y_max = chart::axis_top(per_subset().filter_map(|s| s.statistics.mean), 1.1);
    chart::svg((900, 420), |root| {
        let mut chart = chart::axes(
            root,
            "mean position error per subset of views (runs averaged)",
            0.0..x_max + 1.0,
            0.0..y_max,
        )?;
        chart
            .configure_mesh()
            .x_desc(result.level_label.as_str())
            .y_desc(format!("mean position error ({})", result.unit))
            .y_label_formatter(&|y| chart::tick(*y))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for method in &result.methods {
            let points: Vec<(f64, f64)> = per_subset()
                .filter(|s| &s.method == method)
                .filter_map(|s| s.statistics.mean.map(|m| (s.level, m)))
                .collect();
            chart::method_line(&mut chart, method, &points, 1, 3.0)?;
        }
        chart::legend(&mut chart, SeriesLabelPosition::UpperLeft)
    })
}

/// Mean, std, median, min and max of the run means over every subset, per method, as
/// grouped bars (figs 13, 14).
pub fn summary(result: &ExperimentResult) -> Result<String, DrawError> {
    let stats: Vec<Vec<Option<f64>>> = result
        .methods
        .iter()
        .map(|method| {
            result
                .series
                .iter()
                .find(|s| s.configuration == ALL_SUBSETS && &s.method == method)
                .map_or(vec![None; STATISTICS.len()], |s| values(&s.statistics))
        })
        .collect();
    chart::grouped_bars(
        &format!("run means over every subset: {}", STATISTICS.join(", ")),
        &STATISTICS,
        &result.methods,
        &stats,
        "statistic over the runs of every subset",
        &format!("position error ({})", result.unit),
    )
}
