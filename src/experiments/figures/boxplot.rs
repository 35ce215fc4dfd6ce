//! Box plots of run-level values, one horizontal box per method: median, quartiles,
//! whiskers at 1.5 IQR, outliers marked, the mean as the method's marker, failures counted
//! in the method's label.

use plotters::prelude::*;

use super::chart::{self, Area, DrawError, ValueAxis};
use super::style::{marker, method_style};

/// The box of one set of values.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// Number of finite values.
    pub n: usize,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    /// The smallest value at or above `q1 - 1.5 (q3 - q1)`.
    pub whisker_low: f64,
    /// The largest value at or below `q3 + 1.5 (q3 - q1)`.
    pub whisker_high: f64,
    /// The values beyond the whiskers, ascending.
    pub outliers: Vec<f64>,
    pub mean: f64,
}

impl BoxStats {
    /// The box of the finite values of `values`; `None` when there is none.
    ///
    /// Quartiles are linearly interpolated between order statistics (Hyndman and Fan's
    /// type 7, numpy's default): the quantile `p` of sorted `x_0..x_{n-1}` is
    /// `x_j + g (x_{j+1} - x_j)` with `j + g = p (n - 1)`.
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if sorted.is_empty() {
            return None;
        }
        sorted.sort_by(f64::total_cmp);
        let (q1, median, q3) = (
            quantile(&sorted, 0.25),
            quantile(&sorted, 0.5),
            quantile(&sorted, 0.75),
        );
        let reach = 1.5 * (q3 - q1);
        let (fence_low, fence_high) = (q1 - reach, q3 + reach);
        let inside = || {
            sorted
                .iter()
                .copied()
                .filter(|v| (fence_low..=fence_high).contains(v))
        };
        Some(Self {
            n: sorted.len(),
            q1,
            median,
            q3,
            whisker_low: inside().fold(f64::INFINITY, f64::min),
            whisker_high: inside().fold(f64::NEG_INFINITY, f64::max),
            outliers: sorted
                .iter()
                .copied()
                .filter(|v| !(fence_low..=fence_high).contains(v))
                .collect(),
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
        })
    }
}

/// The type-7 quantile `p` of non-empty ascending `sorted`.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = p * (sorted.len() - 1) as f64;
    let j = h.floor() as usize;
    let g = h - j as f64;
    match sorted.get(j + 1) {
        Some(next) if g > 0.0 => sorted[j] + g * (next - sorted[j]),
        _ => sorted[j],
    }
}

/// One method's values: `None` or non-finite values are failures.
#[derive(Debug, Clone)]
pub struct Group<'a> {
    pub method: &'a str,
    pub values: &'a [Option<f64>],
}

impl Group<'_> {
    fn successes(&self) -> Vec<f64> {
        self.values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect()
    }

    /// The method id, with the failures counted when there are any.
    pub fn label(&self) -> String {
        let failed = self.values.len() - self.successes().len();
        if failed == 0 {
            self.method.to_owned()
        } else {
            format!("{} ({failed} failed)", self.method)
        }
    }
}

/// Pixel height of one box's row.
const ROW: u32 = 34;

/// The canvas height of a box plot of `groups` boxes.
pub fn height(groups: usize) -> u32 {
    ROW * groups.max(1) as u32 + 130
}

/// A whole box-plot figure: `title` over one box per group.
pub fn figure(
    title: &str,
    caption: &str,
    groups: &[Group],
    x_desc: &str,
) -> Result<String, DrawError> {
    chart::svg((1000, 34 + height(groups.len())), |root| {
        let body = chart::titled(root, title)?;
        boxes(&body, caption, groups, x_desc)
    })
}

/// Draws one box per group on `area`, under `caption`, values on a horizontal axis
/// described by `x_desc` (logarithmic when they span more than a decade).
pub fn boxes(area: &Area, caption: &str, groups: &[Group], x_desc: &str) -> Result<(), DrawError> {
    let stats: Vec<Option<BoxStats>> = groups
        .iter()
        .map(|g| BoxStats::of(&g.successes()))
        .collect();
    let labels: Vec<String> = groups.iter().map(Group::label).collect();
    let axis = ValueAxis::of(stats.iter().flatten().flat_map(|s| {
        s.outliers
            .iter()
            .copied()
            .chain([s.whisker_low, s.whisker_high])
    }));
    let n = groups.len().max(1);
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (chart::FONT, 17))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size((longest * 8 + 16).max(60))
        .build_cartesian_2d(axis.range.clone(), n as f64 - 0.5..-0.5)?;
    let label_of = |y: &f64| {
        let k = y.round();
        if (y - k).abs() < 1e-6 && (0.0..n as f64).contains(&k) {
            labels.get(k as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mut mesh = chart::mesh(&mut chart);
    mesh.disable_y_mesh()
        .y_labels(2 * n + 1)
        .y_label_formatter(&label_of)
        .x_desc(axis.desc(x_desc));
    axis.apply(&mut mesh, false);
    mesh.draw()?;
    chart::log_ticks(area, &mut chart, &axis, false)?;
    for (row, (group, stats)) in groups.iter().zip(&stats).enumerate() {
        if let Some(s) = stats {
            draw_box(&mut chart, &axis, row as f64, group.method, s)?;
        }
    }
    Ok(())
}

fn draw_box(
    chart: &mut chart::Chart,
    axis: &ValueAxis,
    y: f64,
    method: &str,
    s: &BoxStats,
) -> Result<(), DrawError> {
    let style = method_style(method);
    let x = |v: f64| axis.map(v);
    let (half, cap) = (0.3, 0.15);
    chart.draw_series([
        Rectangle::new(
            [(x(s.q1), y - half), (x(s.q3), y + half)],
            style.colour.mix(0.3).filled(),
        ),
        Rectangle::new(
            [(x(s.q1), y - half), (x(s.q3), y + half)],
            style.colour.stroke_width(2),
        ),
    ])?;
    chart.draw_series([
        PathElement::new(
            vec![(x(s.whisker_low), y), (x(s.q1), y)],
            style.colour.stroke_width(1),
        ),
        PathElement::new(
            vec![(x(s.q3), y), (x(s.whisker_high), y)],
            style.colour.stroke_width(1),
        ),
        PathElement::new(
            vec![(x(s.whisker_low), y - cap), (x(s.whisker_low), y + cap)],
            style.colour.stroke_width(1),
        ),
        PathElement::new(
            vec![(x(s.whisker_high), y - cap), (x(s.whisker_high), y + cap)],
            style.colour.stroke_width(1),
        ),
        PathElement::new(
            vec![(x(s.median), y - half), (x(s.median), y + half)],
            BLACK.stroke_width(3),
        ),
    ])?;
    chart.draw_series(
        s.outliers
            .iter()
            .map(|&v| Circle::new((x(v), y), 3, style.colour.stroke_width(1))),
    )?;
    chart.draw_series([marker((x(s.mean), y), style, 4.5)])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_interpolate_linearly_between_order_statistics() {
        // Sorted: 1 2 4 7 11 16 22 29 37 100 (n = 10). Type 7: p (n - 1) = 2.25 for the
        // first quartile, 4.5 for the median, 6.75 for the third.
        let values = [22.0, 1.0, 100.0, 7.0, 4.0, 37.0, 2.0, 16.0, 11.0, 29.0];
        let s = BoxStats::of(&values).unwrap();
        assert_eq!(s.n, 10);
        assert!((s.q1 - (4.0 + 0.25 * (7.0 - 4.0))).abs() < 1e-12, "{s:?}");
        assert!(
            (s.median - (11.0 + 0.5 * (16.0 - 11.0))).abs() < 1e-12,
            "{s:?}"
        );
        assert!(
            (s.q3 - (22.0 + 0.75 * (29.0 - 22.0))).abs() < 1e-12,
            "{s:?}"
        );
        // IQR = 27.25 - 4.75 = 22.5; fences -29 and 61: 100 is the only outlier.
        assert_eq!(s.outliers, vec![100.0]);
        assert_eq!((s.whisker_low, s.whisker_high), (1.0, 37.0));
        assert!((s.mean - 22.9).abs() < 1e-12);
    }

    #[test]
    fn with_4k_plus_1_values_the_quartiles_are_order_statistics() {
        // p (n - 1) = k, 2k, 3k exactly: no interpolation, the sorted values of ranks k,
        // 2k, 3k; checked on scrambled values sorted here.
        for k in 1..8usize {
            let n = 4 * k + 1;
            let values: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1009) as f64 * 0.37).collect();
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let s = BoxStats::of(&values).unwrap();
            assert_eq!(
                (s.q1, s.median, s.q3),
                (sorted[k], sorted[2 * k], sorted[3 * k])
            );
        }
    }

    #[test]
    fn a_box_of_one_value_and_of_no_value() {
        let s = BoxStats::of(&[3.0]).unwrap();
        assert_eq!(
            (s.q1, s.median, s.q3, s.whisker_low, s.whisker_high),
            (3.0, 3.0, 3.0, 3.0, 3.0)
        );
        assert!(s.outliers.is_empty());
        assert_eq!(BoxStats::of(&[f64::NAN]), None);
        assert_eq!(BoxStats::of(&[]), None);
    }

    #[test]
    fn a_label_counts_the_failures() {
        let values = [Some(1.0), None, Some(f64::INFINITY), Some(2.0)];
        let group = Group {
            method: "l2",
            values: &values,
        };
        assert_eq!(group.label(), "l2 (2 failed)");
        let group = Group {
            method: "l1",
            values: &values[..1],
        };
        assert_eq!(group.label(), "l1");
    }
}
