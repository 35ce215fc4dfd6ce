//! A sensitivity sweep, one row per configuration: each method's mean error against the
//! noise level, beside each method's paired relative difference to the reference method
//! with its 95 % bootstrap interval (figs 3 to 5).

use std::ops::Range;

use plotters::prelude::*;

use super::chart::{self, Area, DrawError, ValueAxis};
use super::style::method_style;
use super::verdicts;
use crate::experiments::ExperimentResult;
use crate::experiments::comparison::{Interval, compare};

const WIDTH: u32 = 1240;
const ROW_HEIGHT: u32 = 330;

/// The relative difference of one method to the reference at one level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelDifference {
    pub level: f64,
    /// Mean of `(e_m - e_ref) / ((e_m + e_ref) / 2)` over the trials where both succeeded.
    pub mean: f64,
    pub interval: Interval,
}

/// The relative difference of `method` to `reference` at every level of a configuration,
/// from [`compare`] of the reference (first) against the method on that level alone.
pub fn level_differences(
    result: &ExperimentResult,
    configuration: &str,
    reference: &str,
    method: &str,
) -> Vec<LevelDifference> {
    result
        .curve(configuration, reference)
        .filter_map(|a| {
            let b = result.find(configuration, a.level, method)?;
            let key = format!(
                "figure/{configuration}/{reference}/{method}/{}/{}",
                a.level, result.seed
            );
            let c = compare(
                reference,
                method,
                &[(&a.values, &b.values)],
                verdicts::seed(&key),
            );
            (c.pairing.shared > 0).then_some(LevelDifference {
                level: a.level,
                mean: c.mean,
                interval: c.mean_interval,
            })
        })
        .collect()
}

/// The figure, titled `title`.
pub fn sensitivity(result: &ExperimentResult, title: &str) -> Result<String, DrawError> {
    let rows = result.configurations.len().max(1);
    let reference = verdicts::reference(result).unwrap_or_default().to_owned();
    chart::svg((WIDTH, 34 + ROW_HEIGHT * rows as u32), |root| {
        let body = chart::titled(root, title)?;
        let data = chart::with_legend(&body, &chart::method_entries(&result.methods))?;
        for (area, configuration) in data
            .split_evenly((rows, 1))
            .iter()
            .zip(&result.configurations)
        {
            let (width, _) = area.dim_in_pixel();
            let (left, right) = area.split_horizontally(width * 45 / 100);
            absolute(&left, result, configuration)?;
            relative(&right, result, configuration, &reference)?;
        }
        Ok(())
    })
}

/// The padded range of the levels of a configuration.
fn level_range(result: &ExperimentResult, configuration: &str) -> Range<f64> {
    let (mut lo, mut hi) = result
        .series
        .iter()
        .filter(|s| s.configuration == configuration)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.level), b.max(s.level))
        });
    if !(lo < hi) {
        (lo, hi) = (lo.min(0.0) - 0.5, hi.max(0.0) + 0.5);
    }
    let pad = (hi - lo) * 0.03;
    lo - pad..hi + pad
}

fn absolute(area: &Area, result: &ExperimentResult, configuration: &str) -> Result<(), DrawError> {
    let means = || {
        result
            .series
            .iter()
            .filter(move |s| s.configuration == configuration)
            .filter_map(|s| s.statistics.mean)
    };
    let axis = ValueAxis::of(means());
    let mut chart = chart::axes(
        area,
        &format!("mean {} error, {configuration}", result.metric),
        level_range(result, configuration),
        axis.range.clone(),
    )?;
    let mut mesh = chart::mesh(&mut chart);
    mesh.x_desc(result.level_label.as_str())
        .y_desc(axis.desc(&format!("mean {} error ({})", result.metric, result.unit)));
    axis.apply(&mut mesh, true);
    mesh.draw()?;
    chart::log_ticks(area, &mut chart, &axis, true)?;
    for method in &result.methods {
        let points: Vec<(f64, f64)> = result
            .curve(configuration, method)
            .filter_map(|s| {
                let mean = s.statistics.mean.filter(|m| !axis.log || *m > 0.0)?;
                Some((s.level, axis.map(mean)))
            })
            .collect();
        chart::method_line(&mut chart, method, &points, 2, 3.5)?;
    }
    Ok(())
}

fn relative(
    area: &Area,
    result: &ExperimentResult,
    configuration: &str,
    reference: &str,
) -> Result<(), DrawError> {
    let curves: Vec<(&String, Vec<LevelDifference>)> = result
        .methods
        .iter()
        .filter(|m| *m != reference)
        .map(|m| (m, level_differences(result, configuration, reference, m)))
        .collect();
    let extent = curves
        .iter()
        .flat_map(|(_, c)| {
            c.iter()
                .flat_map(|d| [d.interval.low, d.interval.high, d.mean])
        })
        .map(|r| 100.0 * r)
        .fold((0.0f64, 0.0f64), |(lo, hi), r| (lo.min(r), hi.max(r)));
    let pad = ((extent.1 - extent.0) * 0.08).max(0.5);
    let span = extent.1 - extent.0 + 2.0 * pad;
    let decimals = if span >= 10.0 {
        0
    } else if span >= 1.0 {
        1
    } else {
        2
    };
    let mut chart = chart::axes(
        area,
        &format!("error relative to {reference}, {configuration}"),
        level_range(result, configuration),
        extent.0 - pad..extent.1 + pad,
    )?;
    chart::mesh(&mut chart)
        .x_desc(result.level_label.as_str())
        .y_desc(format!("(e - e_{reference}) / mean of both (%), 95 % CI"))
        .y_label_formatter(&|y| format!("{y:.decimals$}"))
        .draw()?;
    let x = level_range(result, configuration);
    chart.draw_series([PathElement::new(
        vec![(x.start, 0.0), (x.end, 0.0)],
        BLACK.mix(0.7).stroke_width(1),
    )])?;
    for (method, curve) in &curves {
        let colour = method_style(method).colour;
        let band: Vec<(f64, f64)> = curve
            .iter()
            .map(|d| (d.level, 100.0 * d.interval.high))
            .chain(
                curve
                    .iter()
                    .rev()
                    .map(|d| (d.level, 100.0 * d.interval.low)),
            )
            .collect();
        chart.draw_series([Polygon::new(band, colour.mix(0.08).filled())])?;
        let points: Vec<(f64, f64)> = curve.iter().map(|d| (d.level, 100.0 * d.mean)).collect();
        chart::method_line(&mut chart, method, &points, 2, 3.5)?;
    }
    Ok(())
}
