//! Error against noise level, one stacked panel per configuration (figs 3 to 5).

use plotters::prelude::*;

use super::DrawError;
use super::style::{marker, marker_shape, method_style};
use crate::experiments::ExperimentResult;

const WIDTH: u32 = 760;
const PANEL_HEIGHT: u32 = 320;

/// Mean error per level and method, a panel per configuration from top to bottom.
pub fn sensitivity(result: &ExperimentResult) -> Result<String, DrawError> {
    let mut svg = String::new();
    {
        let panels = result.configurations.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (WIDTH, PANEL_HEIGHT * panels as u32))
            .into_drawing_area();
        root.fill(&WHITE)?;
        for (area, configuration) in root
            .split_evenly((panels, 1))
            .iter()
            .zip(&result.configurations)
        {
            panel(area, result, configuration)?;
        }
        root.present()?;
    }
    Ok(svg)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    result: &ExperimentResult,
    configuration: &str,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let in_panel = || {
        result
            .series
            .iter()
            .filter(|s| s.configuration == configuration)
    };
    let (mut x_min, mut x_max) = in_panel()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.level), b.max(s.level))
        });
    if !(x_min < x_max) {
        (x_min, x_max) = (x_min.min(0.0) - 0.5, x_max.max(0.0) + 0.5);
    }
    let y_top = in_panel()
        .filter_map(|s| s.statistics.mean)
        .fold(0.0f64, f64::max);
    let y_max = if y_top > 0.0 { y_top * 1.1 } else { 1.0 };
    let pad = (x_max - x_min) * 0.03;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} error, {configuration}", result.metric),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x_min - pad..x_max + pad, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc(result.level_label.as_str())
        .y_desc(format!("mean {} error ({})", result.metric, result.unit))
        .y_label_formatter(&|y| super::tick(*y))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for method in &result.methods {
        let style = method_style(method);
        let points: Vec<(f64, f64)> = result
            .curve(configuration, method)
            .filter_map(|s| s.statistics.mean.map(|m| (s.level, m)))
            .collect();
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                style.colour.stroke_width(2),
            ))?
            .label(method.as_str())
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (24, 0)], style.colour.stroke_width(2))
                    + marker_shape(style, 4.0, (12, 0))
            });
        chart.draw_series(points.iter().map(|&p| marker(p, style, 4.0)))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
