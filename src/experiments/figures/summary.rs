//! Mean, median, std, min and max of the run means, grouped by statistic (figs 8, 11).

use plotters::prelude::*;

use super::DrawError;
use super::style::{marker, marker_shape, method_style};
use crate::experiments::{ExperimentResult, Statistics};

const STATISTICS: [&str; 5] = ["mean", "median", "std", "min", "max"];

fn values(s: &Statistics) -> [Option<f64>; 5] {
    [s.mean, s.median, s.std, s.min, s.max]
}

/// One group of bars per statistic, one bar (with its marker) per method.
pub fn summary(result: &ExperimentResult) -> Result<String, DrawError> {
    let methods = &result.methods;
    let stats: Vec<[Option<f64>; 5]> = methods
        .iter()
        .map(|method| {
            result
                .series
                .iter()
                .find(|s| &s.method == method)
                .map_or([None; 5], |s| values(&s.statistics))
        })
        .collect();
    let y_top = stats
        .iter()
        .flatten()
        .flatten()
        .fold(0.0f64, |a, &b| a.max(b));
    let y_max = if y_top > 0.0 { y_top * 1.3 } else { 1.0 };
    let runs = result.series.first().map_or(0, |s| s.values.len());
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 460)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "statistics of the {runs} run means, {}",
                    result.configurations.join(", ")
                ),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(78)
            .build_cartesian_2d(-0.5..4.5, 0.0..y_max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(10)
            .x_label_formatter(&|x: &f64| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && (0.0..5.0).contains(&k) {
                    STATISTICS[k as usize].to_owned()
                } else {
                    String::new()
                }
            })
            .x_desc("statistic over the runs")
            .y_desc(format!("mean 3D error of a run ({})", result.unit))
            .y_label_formatter(&|y| super::tick(*y))
            .draw()?;
        let width = 0.8 / methods.len().max(1) as f64;
        for (m, method) in methods.iter().enumerate() {
            let style = method_style(method);
            let offset = (m as f64 - (methods.len() as f64 - 1.0) / 2.0) * width;
            let bars: Vec<(f64, f64)> = stats[m]
                .iter()
                .enumerate()
                .filter_map(|(k, v)| v.map(|v| (k as f64 + offset, v)))
                .collect();
            chart
                .draw_series(bars.iter().map(|&(x, v)| {
                    Rectangle::new(
                        [(x - width * 0.45, 0.0), (x + width * 0.45, v)],
                        style.colour.mix(0.55).filled(),
                    )
                }))?
                .label(method.as_str())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + Rectangle::new([(4, -6), (20, 6)], style.colour.mix(0.55).filled())
                        + marker_shape(style, 4.0, (12, 0))
                });
            chart.draw_series(bars.iter().map(|&p| marker(p, style, 4.0)))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    Ok(svg)
}
