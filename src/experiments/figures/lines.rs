//! Error against noise level, one stacked panel per configuration (figs 3 to 5).

use plotters::prelude::*;

use super::chart::{self, Area, DrawError};
use crate::experiments::ExperimentResult;

const WIDTH: u32 = 760;
const PANEL_HEIGHT: u32 = 320;

/// Mean error per level and method, a panel per configuration from top to bottom.
pub fn sensitivity(result: &ExperimentResult) -> Result<String, DrawError> {
    let panels = result.configurations.len().max(1);
    chart::svg((WIDTH, PANEL_HEIGHT * panels as u32), |root| {
        for (area, configuration) in root
            .split_evenly((panels, 1))
            .iter()
            .zip(&result.configurations)
        {
            panel(area, result, configuration)?;
        }
        Ok(())
    })
}

fn panel(area: &Area, result: &ExperimentResult, configuration: &str) -> Result<(), DrawError> {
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
    let y_max = chart::axis_top(in_panel().filter_map(|s| s.statistics.mean), 1.1);
    let pad = (x_max - x_min) * 0.03;
    let mut chart = chart::axes(
        area,
        &format!("{} error, {configuration}", result.metric),
        x_min - pad..x_max + pad,
        0.0..y_max,
    )?;
    chart
        .configure_mesh()
        .x_desc(result.level_label.as_str())
        .y_desc(format!("mean {} error ({})", result.metric, result.unit))
        .y_label_formatter(&|y| chart::tick(*y))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for method in &result.methods {
        let points: Vec<(f64, f64)> = result
            .curve(configuration, method)
            .filter_map(|s| s.statistics.mean.map(|m| (s.level, m)))
            .collect();
        chart::method_line(&mut chart, method, &points, 2, 4.0)?;
    }
    chart::legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
