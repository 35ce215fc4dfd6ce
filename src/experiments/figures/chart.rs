//! The canvas, axes and tick labels, legend and per-method series every figure shares, so
//! that the figures look alike and a change of look is made in one place, and the error a
//! drawing can fail with.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::style::{marker, marker_shape, method_style};

/// Errors of the drawing backend (none are expected with the fixed canvas sizes).
pub(crate) type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// A drawing area of an SVG canvas.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// A 2D chart with `f64` axes on an SVG canvas.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws on a white SVG canvas of `size` pixels and returns the SVG text.
pub(crate) fn svg(
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), DrawError>,
) -> Result<String, DrawError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(svg)
}

/// The top of a value axis that starts at 0: the largest value times `headroom`, or 1 when
/// there is no positive value (an empty or all-zero figure still gets a valid axis).
pub(crate) fn axis_top(values: impl IntoIterator<Item = f64>, headroom: f64) -> f64 {
    let top = values.into_iter().fold(0.0f64, f64::max);
    if top > 0.0 { top * headroom } else { 1.0 }
}

/// Axes under an 18 px caption, with room for the tick labels and axis descriptions.
pub(crate) fn axes<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'b>, DrawError> {
    Ok(ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x, y)?)
}

/// The legend of the labelled series, in a translucent framed box at `position`.
pub(crate) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawError>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// One method's curve: a line of `stroke` px through `points` with the method's marker of
/// `radius` px at each, labelled with the method id in the legend.
pub(crate) fn method_line<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    method: &str,
    points: &[(f64, f64)],
    stroke: u32,
    radius: f64,
) -> Result<(), DrawError> {
    let style = method_style(method);
    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            style.colour.stroke_width(stroke),
        ))?
        .label(method)
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (24, 0)], style.colour.stroke_width(2))
                + marker_shape(style, 4.0, (12, 0))
        });
    chart.draw_series(points.iter().map(|&p| marker(p, style, radius)))?;
    Ok(())
}

/// Grouped bars: one group per statistic, one bar per method (with its marker on top).
///
/// `values[m][k]` is statistic `k` of method `m`; a missing value draws no bar.
pub(crate) fn grouped_bars(
    caption: &str,
    statistics: &[&str],
    methods: &[String],
    values: &[Vec<Option<f64>>],
    x_desc: &str,
    y_desc: &str,
) -> Result<String, DrawError> {
    let y_max = axis_top(values.iter().flatten().flatten().copied(), 1.3);
    let groups = statistics.len();
    svg((900, 460), |root| {
        let mut chart = axes(root, caption, -0.5..groups as f64 - 0.5, 0.0..y_max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups * 2)
            .x_label_formatter(&|x: &f64| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && (0.0..groups as f64).contains(&k) {
                    statistics[k as usize].to_owned()
                } else {
                    String::new()
                }
            })
            .x_desc(x_desc)
            .y_desc(y_desc)
            .y_label_formatter(&|y| tick(*y))
            .draw()?;
        let width = 0.8 / methods.len().max(1) as f64;
        for (m, (method, values)) in methods.iter().zip(values).enumerate() {
            let style = method_style(method);
            let offset = (m as f64 - (methods.len() as f64 - 1.0) / 2.0) * width;
            let bars: Vec<(f64, f64)> = values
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
        legend(&mut chart, SeriesLabelPosition::UpperLeft)
    })
}

/// An axis tick label: 3 significant digits, scientific only for tiny or huge values.
pub(crate) fn tick(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 {
        "0".to_owned()
    } else if !(1e-3..1e4).contains(&magnitude) {
        format!("{value:.2e}")
    } else {
        let decimals = (2 - magnitude.log10().floor() as i32).max(0) as usize;
        format!("{value:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axis_top_leaves_headroom_and_survives_empty_input() {
        assert_eq!(axis_top([1.0, 4.0, 2.0], 1.5), 6.0);
        assert_eq!(axis_top([], 1.5), 1.0);
        assert_eq!(axis_top([0.0, -3.0], 1.5), 1.0);
    }

    #[test]
    fn grouped_bars_draw_one_bar_per_present_value() {
        let methods = vec!["midpoint".to_owned(), "l2".to_owned()];
        let values = vec![vec![Some(1.0), None], vec![Some(2.0), Some(3.0)]];
        let svg =
            grouped_bars("caption", &["mean", "max"], &methods, &values, "x", "y").expect("drawn");
        assert!(svg.starts_with("<svg"), "{svg}");
        let bars_and_swatch = |method: &str| {
            let RGBColor(r, g, b) = method_style(method).colour;
            svg.matches(&format!("opacity=\"0.55\" fill=\"#{r:02X}{g:02X}{b:02X}\""))
                .count()
        };
        // a bar per present value, plus the method's legend swatch
        assert_eq!(bars_and_swatch("midpoint"), 1 + 1, "{svg}");
        assert_eq!(bars_and_swatch("l2"), 2 + 1, "{svg}");
    }
}
