//! One colour and one marker per method, the same in every figure.

use plotters::element::{Drawable, PointCollection, Polygon};
use plotters::prelude::DrawingBackend;
use plotters::style::{RGBColor, ShapeStyle};
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// Marker shapes, drawn as filled polygons so no font or symbol glyph is needed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Pentagon,
    Hexagon,
    Star,
    Cross,
}

/// How a method is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodStyle {
    pub colour: RGBColor,
    pub marker: Marker,
}

/// The fixed style table, by method id; ids not listed get a style from their hash.
const STYLES: &[(&str, RGBColor, Marker)] = &[
    ("midpoint", RGBColor(31, 119, 180), Marker::Circle),
    ("l2", RGBColor(214, 39, 40), Marker::Square),
    ("l1", RGBColor(255, 127, 14), Marker::TriangleUp),
    ("irmp", RGBColor(44, 160, 44), Marker::Diamond),
    ("angular-l1", RGBColor(148, 103, 189), Marker::TriangleDown),
    ("angular-l2", RGBColor(140, 86, 75), Marker::Pentagon),
    ("angular-linf", RGBColor(227, 119, 194), Marker::Hexagon),
    ("dlt", RGBColor(127, 127, 127), Marker::Star),
    ("lindstrom", RGBColor(188, 189, 34), Marker::Square),
    ("wmidpoint", RGBColor(23, 190, 207), Marker::Circle),
    ("uncertainty", RGBColor(0, 0, 0), Marker::Cross),
    ("linf", RGBColor(128, 0, 64), Marker::Diamond),
];

const FALLBACK_COLOURS: &[RGBColor] = &[
    RGBColor(0, 128, 128),
    RGBColor(128, 0, 64),
    RGBColor(255, 152, 150),
    RGBColor(197, 176, 213),
];

const FALLBACK_MARKERS: &[Marker] = &[Marker::Hexagon, Marker::Star, Marker::Cross];

/// The style of a method id (stable: a fixed table, then a hash of the id).
pub fn method_style(id: &str) -> MethodStyle {
    if let Some(&(_, colour, marker)) = STYLES.iter().find(|(known, ..)| *known == id) {
        return MethodStyle { colour, marker };
    }
    let hash = id.bytes().fold(0usize, |h, b| {
        h.wrapping_mul(31).wrapping_add(usize::from(b))
    });
    MethodStyle {
        colour: FALLBACK_COLOURS[hash % FALLBACK_COLOURS.len()],
        marker: FALLBACK_MARKERS[hash / FALLBACK_COLOURS.len() % FALLBACK_MARKERS.len()],
    }
}

/// Marker vertices around (0, 0), in pixels (y down), for a marker of radius `r`.
fn vertices(marker: Marker, r: f64) -> Vec<(i32, i32)> {
    let polygon = |n: usize, phase_deg: f64, radius: &dyn Fn(usize) -> f64| -> Vec<(i32, i32)> {
        (0..n)
            .map(|k| {
                let angle = (phase_deg + 360.0 * k as f64 / n as f64).to_radians();
                let rk = radius(k);
                (
                    (rk * angle.cos()).round() as i32,
                    (rk * angle.sin()).round() as i32,
                )
            })
            .collect()
    };
    match marker {
        Marker::Circle => polygon(16, 0.0, &|_| r),
        Marker::Square => polygon(4, 45.0, &|_| r * 1.2),
        Marker::TriangleUp => polygon(3, -90.0, &|_| r * 1.3),
        Marker::TriangleDown => polygon(3, 90.0, &|_| r * 1.3),
        Marker::Diamond => polygon(4, 0.0, &|_| r * 1.3),
        Marker::Pentagon => polygon(5, -90.0, &|_| r * 1.15),
        Marker::Hexagon => polygon(6, 0.0, &|_| r * 1.1),
        Marker::Star => polygon(10, -90.0, &|k| if k % 2 == 0 { r * 1.5 } else { r * 0.6 }),
        Marker::Cross => {
            let (a, b) = ((r * 1.3).round() as i32, (r * 0.45).round() as i32);
            vec![
                (-b, -a),
                (b, -a),
                (b, -b),
                (a, -b),
                (a, b),
                (b, b),
                (b, a),
                (-b, a),
                (-b, b),
                (-a, b),
                (-a, -b),
                (-b, -b),
            ]
        }
    }
}

/// A marker at a data coordinate: a filled polygon of fixed pixel size.
#[derive(Debug, Clone)]
pub struct MarkerElement<C> {
    coord: C,
    offsets: Vec<(i32, i32)>,
    style: ShapeStyle,
}

/// A marker element at `coord`, usable in series.
pub fn marker<C>(coord: C, style: MethodStyle, radius: f64) -> MarkerElement<C> {
    MarkerElement {
        coord,
        offsets: vertices(style.marker, radius),
        style: ShapeStyle::from(&style.colour).filled(),
    }
}

impl<'a, C> PointCollection<'a, C> for &'a MarkerElement<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.coord)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for MarkerElement<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        match points.next() {
            Some((x, y)) => backend.fill_polygon(
                self.offsets.iter().map(|(dx, dy)| (x + dx, y + dy)),
                &self.style,
            ),
            None => Ok(()),
        }
    }
}

/// The marker polygon centred at the pixel offset `(dx, dy)` (for legends).
pub fn marker_shape(style: MethodStyle, radius: f64, (dx, dy): (i32, i32)) -> Polygon<(i32, i32)> {
    let shifted: Vec<(i32, i32)> = vertices(style.marker, radius)
        .into_iter()
        .map(|(x, y)| (x + dx, y + dy))
        .collect();
    Polygon::new(shifted, ShapeStyle::from(&style.colour).filled())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_methods_have_distinct_colours_and_markers() {
        let paper = ["midpoint", "l2", "l1", "irmp", "angular-l1", "angular-l2"];
        for (i, a) in paper.iter().enumerate() {
            for b in &paper[i + 1..] {
                let (sa, sb) = (method_style(a), method_style(b));
                assert!(sa.colour != sb.colour && sa.marker != sb.marker, "{a} {b}");
            }
        }
        let all: Vec<MethodStyle> = crate::triangulation::Method::ALL
            .iter()
            .map(|m| method_style(m.id()))
            .collect();
        for (i, a) in all.iter().enumerate() {
            assert!(
                all[i + 1..].iter().all(|b| b != a),
                "two methods share a style"
            );
        }
        assert_eq!(method_style("something-new"), method_style("something-new"));
    }
}
