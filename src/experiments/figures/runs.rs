//! Per-run mean point error with std error bars, for the first runs (figs 7 and 10).

use plotters::prelude::*;

use super::chart::{self, DrawError};
use super::style::{marker, method_style};
use crate::experiments::ExperimentResult;

/// Mean +- std of the point errors of runs 1 to `shown`, one offset column per method.
pub fn runs(result: &ExperimentResult, shown: usize, title: &str) -> Result<String, DrawError> {
    let methods = &result.methods;
    let shown = shown.max(1);
    let bar = |m: usize, run: usize| {
        let series = result.series.iter().find(|s| s.method == methods[m])?;
        let stats = series.runs.get(run)?.statistics;
        Some((stats.mean?, stats.std.unwrap_or(0.0)))
    };
    let y_max = chart::axis_top(
        (0..methods.len())
            .flat_map(|m| (0..shown).filter_map(move |r| bar(m, r)))
            .map(|(mean, std)| mean + std),
        1.1,
    );
    chart::svg((1100, 500), |root| {
        let body = chart::titled(root, title)?;
        let data = chart::with_legend(&body, &chart::method_entries(methods))?;
        let mut chart = chart::axes(
            &data,
            &format!(
                "mean and std of the point errors, runs 1 to {shown}, {}",
                result.configurations.join(", ")
            ),
            0.4..shown as f64 + 0.6,
            0.0..y_max,
        )?;
        chart::mesh(&mut chart)
            .disable_x_mesh()
            .x_labels(shown.min(20))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("run")
            .y_desc(format!(
                "3D error after similarity alignment ({})",
                result.unit
            ))
            .y_label_formatter(&|y| chart::tick(*y))
            .draw()?;
        let width = 0.7 / methods.len().max(1) as f64;
        for (m, method) in methods.iter().enumerate() {
            let style = method_style(method);
            let offset = (m as f64 - (methods.len() as f64 - 1.0) / 2.0) * width;
            let bars: Vec<(f64, f64, f64)> = (0..shown)
                .filter_map(|r| bar(m, r).map(|(mean, std)| (r as f64 + 1.0 + offset, mean, std)))
                .collect();
            let cap = width * 0.3;
            chart.draw_series(bars.iter().map(|&(x, mean, std)| {
                PathElement::new(
                    vec![
                        (x - cap, mean - std),
                        (x + cap, mean - std),
                        (x, mean - std),
                        (x, mean + std),
                        (x - cap, mean + std),
                        (x + cap, mean + std),
                    ],
                    style.colour.stroke_width(1),
                )
            }))?;
            chart.draw_series(
                bars.iter()
                    .map(|&(x, mean, _)| marker((x, mean), style, 4.0)),
            )?;
        }
        Ok(())
    })
}
