//! The canvas, title, axes and tick labels, the legend beside the data and the per-method
//! series every figure shares, so that the figures look alike and a change of look is made
//! in one place, and the error a drawing can fail with.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{MethodStyle, marker, marker_shape, method_style};

/// The font family of every text: the family of the font bundled for rasterising
/// (`assets/fonts/`), then any sans-serif face for a browser without it.
pub(crate) const FONT: &str = "DejaVu Sans, sans-serif";

/// Errors of the drawing backend (none are expected with the fixed canvas sizes).
pub(crate) type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// A drawing area of an SVG canvas.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// A 2D chart with `f64` axes on an SVG canvas.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Height of the figure title band, in pixels.
const TITLE_HEIGHT: u32 = 34;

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

/// Writes `title` across the top of `root` and returns the area below it.
pub(crate) fn titled<'a>(root: &Area<'a>, title: &str) -> Result<Area<'a>, DrawError> {
    let (band, rest) = root.split_vertically(TITLE_HEIGHT);
    band.draw(&Text::new(
        title.to_owned(),
        (12, 9),
        (FONT, 21).into_font().color(&BLACK),
    ))?;
    Ok(rest)
}

/// A value axis: linear from 0, or logarithmic (the chart then holds `log10` of the
/// values) when the positive values span more than a decade.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ValueAxis {
    pub log: bool,
    /// The chart's range (of `log10` values on a log axis).
    pub range: Range<f64>,
}

impl ValueAxis {
    /// The axis for `values` (non-finite ones ignored); linear when any value is <= 0.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let finite: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(0.0f64, f64::max);
        if lo > 0.0 && hi / lo > 10.0 {
            let (a, b) = (lo.log10(), hi.log10());
            let pad = (b - a) * 0.06;
            Self {
                log: true,
                range: a - pad..b + pad,
            }
        } else {
            Self {
                log: false,
                range: 0.0..axis_top(finite, 1.1),
            }
        }
    }

    /// A value as a chart coordinate.
    pub fn map(&self, value: f64) -> f64 {
        if self.log { value.log10() } else { value }
    }

    /// The values of a log axis's ticks: 1, 2 and 5 times the powers of ten inside its
    /// range (the powers alone past 3 decades); none on a linear axis.
    pub fn log_ticks(&self) -> Vec<f64> {
        if !self.log {
            return Vec::new();
        }
        let steps: &[f64] = if self.range.end - self.range.start > 3.0 {
            &[1.0]
        } else {
            &[1.0, 2.0, 5.0]
        };
        let first = self.range.start.floor() as i32;
        let last = self.range.end.ceil() as i32;
        (first..=last)
            .flat_map(|k| steps.iter().map(move |s| s * 10f64.powi(k)))
            .filter(|v| self.range.contains(&v.log10()))
            .collect()
    }

    /// Sets a mesh's labels of this axis (`vertical`: the y axis): the formatter on a
    /// linear axis, none on a log axis (see [`log_ticks`]).
    pub fn apply<'a, 'b, 'c>(&'c self, mesh: &mut Mesh<'a, 'b, 'c>, vertical: bool) {
        match (self.log, vertical) {
            (false, true) => {
                mesh.y_label_formatter(&|y| tick(*y));
            }
            (false, false) => {
                mesh.x_label_formatter(&|x| tick(*x));
            }
            (true, true) => {
                mesh.y_labels(0).disable_y_mesh();
            }
            (true, false) => {
                mesh.x_labels(0).disable_x_mesh();
            }
        }
    }

    /// The axis description, saying when the scale is logarithmic.
    pub fn desc(&self, what: &str) -> String {
        if self.log {
            format!("{what}, log scale")
        } else {
            what.to_owned()
        }
    }
}

/// The top of a value axis that starts at 0: the largest value times `headroom`, or 1 when
/// there is no positive value (an empty or all-zero figure still gets a valid axis).
pub(crate) fn axis_top(values: impl IntoIterator<Item = f64>, headroom: f64) -> f64 {
    let top = values.into_iter().fold(0.0f64, f64::max);
    if top > 0.0 { top * headroom } else { 1.0 }
}

/// Axes under a 16 px panel caption, with room for the tick labels and axis descriptions.
pub(crate) fn axes<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'b>, DrawError> {
    Ok(ChartBuilder::on(area)
        .caption(caption, (FONT, 17))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x, y)?)
}

/// The mesh configuration of a [`Chart`].
pub(crate) type Mesh<'a, 'b, 'c> =
    plotters::chart::MeshStyle<'a, 'c, RangedCoordf64, RangedCoordf64, SVGBackend<'b>>;

/// Grid lines, tick marks and labels at [`ValueAxis::log_ticks`] of a log value axis
/// (`vertical`: the y axis), the labels drawn on `area`, the chart's area.
pub(crate) fn log_ticks(
    area: &Area,
    chart: &mut Chart,
    axis: &ValueAxis,
    vertical: bool,
) -> Result<(), DrawError> {
    let (x, y) = (chart.x_range(), chart.y_range());
    let base = area.get_base_pixel();
    let font = (FONT, 13).into_font().color(&BLACK);
    for value in axis.log_ticks() {
        let at = axis.map(value);
        let (line, anchor) = if vertical {
            (vec![(x.start, at), (x.end, at)], (x.start, at))
        } else {
            (vec![(at, y.start), (at, y.end)], (at, y.start))
        };
        chart.draw_series([PathElement::new(line, BLACK.mix(0.12))])?;
        let (px, py) = chart.backend_coord(&anchor);
        let (px, py) = (px - base.0, py - base.1);
        let (mark, text, pos) = if vertical {
            (
                [(px - 5, py), (px, py)],
                (px - 8, py),
                Pos::new(HPos::Right, VPos::Center),
            )
        } else {
            (
                [(px, py), (px, py + 5)],
                (px, py + 8),
                Pos::new(HPos::Center, VPos::Top),
            )
        };
        area.draw(&PathElement::new(mark.to_vec(), BLACK.stroke_width(1)))?;
        area.draw(&Text::new(short_tick(value), text, font.clone().pos(pos)))?;
    }
    Ok(())
}

/// The tick label and axis description fonts of [`axes`].
pub(crate) fn mesh<'a, 'b, 'c>(chart: &'c mut Chart<'a, 'b>) -> Mesh<'a, 'b, 'c> {
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12));
    mesh
}

/// Width of the legend strip of `labels`, in pixels.
fn legend_width(labels: &[String]) -> u32 {
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    (longest as u32 * 8 + 56).clamp(110, 260)
}

/// Splits a strip off the right of `area`, draws one legend entry (line and marker) per
/// method in it, and
/// returns the area left for the data: the legend never covers a data point.
pub(crate) fn with_legend<'a>(
    area: &Area<'a>,
    entries: &[(String, MethodStyle)],
) -> Result<Area<'a>, DrawError> {
    let labels: Vec<String> = entries.iter().map(|(l, _)| l.clone()).collect();
    let (width, _) = area.dim_in_pixel();
    let (data, strip) = area.split_horizontally(width.saturating_sub(legend_width(&labels)));
    let font = (FONT, 14).into_font().color(&BLACK);
    for (i, (label, style)) in entries.iter().enumerate() {
        let y = 40 + 22 * i as i32;
        let colour = style.colour;
        strip.draw(
            &(EmptyElement::at((8, y))
                + PathElement::new(vec![(0, 0), (26, 0)], colour.stroke_width(2))
                + marker_shape(*style, 4.0, (13, 0))),
        )?;
        strip.draw(&Text::new(label.clone(), (42, y - 7), font.clone()))?;
    }
    Ok(data)
}

/// The legend entries of method ids, in order.
pub(crate) fn method_entries(methods: &[String]) -> Vec<(String, MethodStyle)> {
    methods
        .iter()
        .map(|m| (m.clone(), method_style(m)))
        .collect()
}

/// One method's curve: a line of `stroke` px through `points` with the method's marker of
/// `radius` px at each.
pub(crate) fn method_line<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    method: &str,
    points: &[(f64, f64)],
    stroke: u32,
    radius: f64,
) -> Result<(), DrawError> {
    let style = method_style(method);
    chart.draw_series(LineSeries::new(
        points.iter().copied(),
        style.colour.stroke_width(stroke),
    ))?;
    chart.draw_series(points.iter().map(|&p| marker(p, style, radius)))?;
    Ok(())
}

/// A tick label of a 1-2-5 value: [`tick`] without trailing zeros (`0.05`, `10`).
fn short_tick(value: f64) -> String {
    let label = tick(value);
    if label.contains('.') && !label.contains('e') {
        label.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        label
    }
}

/// An axis tick label: 3 significant digits, scientific only for tiny or huge values.
pub(crate) fn tick(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || magnitude < 1e-12 {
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
    fn log_ticks_drop_trailing_zeros() {
        assert_eq!(short_tick(0.05), "0.05");
        assert_eq!(short_tick(10.0), "10");
        assert_eq!(short_tick(2.0), "2");
        assert_eq!(short_tick(1e-3 * (1.0 + 1e-15)), "0.001");
        assert_eq!(short_tick(1e5), "1.00e5");
    }

    #[test]
    fn a_value_axis_is_logarithmic_only_past_a_decade_of_positive_values() {
        let linear = ValueAxis::of([1.0, 9.0]);
        assert!(!linear.log);
        assert_eq!(linear.range.start, 0.0);
        let log = ValueAxis::of([0.01, 2.0]);
        assert!(log.log);
        assert!(log.range.start < -2.0 && log.range.end > 2f64.log10());
        assert_eq!(log.map(100.0), 2.0);
        assert!(
            !ValueAxis::of([0.0, 0.01, 2.0]).log,
            "a zero cannot be drawn on a log axis"
        );
        assert!(!ValueAxis::of([]).log);
        let ticks = ValueAxis {
            log: true,
            range: -1.2..0.9,
        }
        .log_ticks();
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12 * y)
        };
        assert!(close(&ticks, &[0.1, 0.2, 0.5, 1.0, 2.0, 5.0]), "{ticks:?}");
        let wide = ValueAxis {
            log: true,
            range: -3.5..1.2,
        };
        let ticks = wide.log_ticks();
        assert!(close(&ticks, &[0.001, 0.01, 0.1, 1.0, 10.0]), "{ticks:?}");
    }
}
