//! Real-data figures: mean error per subset of views (fig 12) and the five summary
//! statistics of the run means over every subset (figs 13, 14).

use plotters::prelude::*;

use super::DrawError;
use super::style::{marker, marker_shape, method_style};
use crate::experiments::{ALL_SUBSETS, ExperimentResult, Statistics};

const WIDTH: u32 = 900;

/// Reads one summary statistic.
type Pick = fn(&Statistics) -> Option<f64>;
const HEIGHT: u32 = 420;

/// Mean over the runs of each subset, per method, against the subset number (fig 12).
pub fn subsets(result: &ExperimentResult) -> Result<String, DrawError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let per_subset = || {
            result
                .series
                .iter()
                .filter(|s| s.configuration != ALL_SUBSETS)
        };
        let x_max = per_subset().map(|s| s.level).fold(1.0, f64::max);
        let y_top = per_subset()
            .filter_map(|s| s.statistics.mean)
            .fold(0.0f64, f64::max);
        let y_max = if y_top > 0.0 { y_top * 1.1 } else { 1.0 };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "mean position error per subset of views (runs averaged)",
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(78)
            .build_cartesian_2d(0.0..x_max + 1.0, 0.0..y_max)?;
        chart
            .configure_mesh()
            .x_desc(result.level_label.as_str())
            .y_desc(format!("mean position error ({})", result.unit))
            .y_label_formatter(&|y| format!("{y:.3e}"))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for method in &result.methods {
            let style = method_style(method);
            let points: Vec<(f64, f64)> = per_subset()
                .filter(|s| &s.method == method)
                .filter_map(|s| s.statistics.mean.map(|m| (s.level, m)))
                .collect();
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    style.colour.stroke_width(1),
                ))?
                .label(method.as_str())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (24, 0)], style.colour.stroke_width(2))
                        + marker_shape(style, 4.0, (12, 0))
                });
            chart.draw_series(points.iter().map(|&p| marker(p, style, 3.0)))?;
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

/// Mean, std, median, min and max of the run means over every subset, per method, as
/// grouped bars (figs 13, 14).
pub fn summary(result: &ExperimentResult) -> Result<String, DrawError> {
    let pooled: Vec<_> = result
        .series
        .iter()
        .filter(|s| s.configuration == ALL_SUBSETS)
        .collect();
    let statistics: [(&str, Pick); 5] = [
        ("mean", |s| s.mean),
        ("std", |s| s.std),
        ("median", |s| s.median),
        ("min", |s| s.min),
        ("max", |s| s.max),
    ];
    let y_top = pooled
        .iter()
        .flat_map(|s| statistics.iter().filter_map(|(_, f)| f(&s.statistics)))
        .fold(0.0f64, f64::max);
    let y_max = if y_top > 0.0 { y_top * 1.1 } else { 1.0 };
    let methods = result.methods.len().max(1) as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "run means over every subset: {}",
                    statistics.map(|(n, _)| n).join(", ")
                ),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(78)
            .build_cartesian_2d(0.0..statistics.len() as f64, 0.0..y_max)?;
        chart
            .configure_mesh()
            .x_labels(statistics.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 1e-9 && i < statistics.len() {
                    statistics[i].0.to_owned()
                } else {
                    String::new()
                }
            })
            .y_desc(format!("position error ({})", result.unit))
            .y_label_formatter(&|y| format!("{y:.3e}"))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (m, method) in result.methods.iter().enumerate() {
            let style = method_style(method);
            let Some(series) = pooled.iter().find(|s| &s.method == method) else {
                continue;
            };
            let width = 0.8 / methods;
            let bars: Vec<Rectangle<(f64, f64)>> = statistics
                .iter()
                .enumerate()
                .filter_map(|(i, (_, f))| {
                    let value = f(&series.statistics)?;
                    let x0 = i as f64 + 0.1 + m as f64 * width;
                    Some(Rectangle::new(
                        [(x0, 0.0), (x0 + width * 0.9, value)],
                        style.colour.filled(),
                    ))
                })
                .collect();
            chart
                .draw_series(bars)?
                .label(method.as_str())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + Rectangle::new([(0, -5), (20, 5)], style.colour.filled())
                });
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
