//! The scene of a reconstruction: cameras, the point region, and its image in every
//! camera (figs 6 and 9).

use nalgebra::{Vector2, Vector3};
use plotters::prelude::*;

use super::chart::{self, Area, DrawError};
use super::style::PALETTE;
use crate::experiments::{Region, Rig, RigCamera};

const CAMERA_COLOUR: RGBColor = PALETTE[0];
const BOX_COLOUR: RGBColor = PALETTE[1];

/// The 12 edges of a box, as pairs of corner indices (corners differ in one bit).
fn edges() -> impl Iterator<Item = (usize, usize)> {
    (0..8usize).flat_map(|i| {
        (0..3)
            .map(move |bit| (i, i ^ (1 << bit)))
            .filter(|(a, b)| a < b)
    })
}

/// A 3D view of the cameras (centre and frustum) and the region, beside the region's
/// image in every camera.
pub fn scene(rig: &Rig, region: &Region, title: &str) -> Result<String, DrawError> {
    let cameras = rig.cameras()?;
    let corners = region.corners();
    chart::svg((1120, 674), |root| {
        let body = chart::titled(root, title)?;
        let (left, right) = body.split_horizontally(640);
        world_view(&left, &cameras, &corners, &rig.name())?;
        for (i, (area, camera)) in right
            .split_evenly((cameras.len(), 1))
            .iter()
            .zip(&cameras)
            .enumerate()
        {
            image_view(area, i, camera, &corners)?;
        }
        Ok(())
    })
}

/// World point -> plotters 3D coordinate (plotters draws its y axis upwards: world z).
fn plot(p: &Vector3<f64>) -> (f64, f64, f64) {
    (p.x, p.z, p.y)
}

fn world_view(
    area: &Area,
    cameras: &[RigCamera],
    corners: &[Vector3<f64>; 8],
    name: &str,
) -> Result<(), DrawError> {
    let frustum_depth = 1.5;
    let frusta: Vec<(Vector3<f64>, [Vector3<f64>; 4])> = cameras
        .iter()
        .map(|c| {
            let centre = *c.camera.center();
            let image_corners = [
                (-0.5, -0.5),
                (c.width - 0.5, -0.5),
                (c.width - 0.5, c.height - 0.5),
                (-0.5, c.height - 0.5),
            ];
            let far = image_corners.map(|(u, v)| {
                let ray = c.camera.direction_in_world(&Vector2::new(u, v));
                let depth = ray.dot(&(c.camera.world_from_cam_rotation() * Vector3::z()));
                centre + ray * (frustum_depth / depth)
            });
            (centre, far)
        })
        .collect();
    let all: Vec<Vector3<f64>> = corners
        .iter()
        .copied()
        .chain(
            frusta
                .iter()
                .flat_map(|(c, far)| std::iter::once(*c).chain(far.iter().copied())),
        )
        .collect();
    let range = |axis: usize| {
        let (lo, hi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            });
        let pad = (hi - lo).max(1.0) * 0.08;
        lo - pad..hi + pad
    };
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("cameras and point region, {name} (world units, z up)"),
            (chart::FONT, 16),
        )
        .margin(16)
        .build_cartesian_3d(range(0), range(2), range(1))?;
    chart.with_projection(|mut projection| {
        projection.yaw = 0.9;
        projection.pitch = 0.35;
        projection.scale = 0.85;
        projection.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(BLACK.mix(0.08))
        .max_light_lines(3)
        .draw()?;
    let text = (chart::FONT, 13).into_font().color(&BLACK);
    let (x_end, y_end, z_end) = (range(0).end, range(1).end, range(2).end);
    let (x_lo, y_lo, z_lo) = (range(0).start, range(1).start, range(2).start);
    for (label, at) in [
        ("x", Vector3::new(x_end, y_lo, z_lo)),
        ("y", Vector3::new(x_lo, y_end, z_lo)),
        ("z", Vector3::new(x_lo, y_lo, z_end)),
    ] {
        chart.draw_series(std::iter::once(Text::new(label, plot(&at), text.clone())))?;
    }
    chart
        .draw_series(edges().map(|(a, b)| {
            PathElement::new(
                vec![plot(&corners[a]), plot(&corners[b])],
                BOX_COLOUR.stroke_width(2),
            )
        }))?
        .label("point region (box)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BOX_COLOUR.stroke_width(2)));
    for (i, (centre, far)) in frusta.iter().enumerate() {
        let mut lines: Vec<Vec<(f64, f64, f64)>> =
            far.iter().map(|f| vec![plot(centre), plot(f)]).collect();
        lines.push(
            far.iter()
                .chain(std::iter::once(&far[0]))
                .map(plot)
                .collect(),
        );
        let drawn = chart.draw_series(
            lines
                .into_iter()
                .map(|line| PathElement::new(line, CAMERA_COLOUR.stroke_width(1))),
        )?;
        if i == 0 {
            drawn
                .label("cameras (centre and frustum)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], CAMERA_COLOUR.stroke_width(1))
                });
        }
        chart.draw_series(std::iter::once(Circle::new(
            plot(centre),
            4,
            CAMERA_COLOUR.filled(),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("camera {}", i + 1),
            plot(&(centre + Vector3::new(0.0, 0.0, 0.4))),
            text.clone(),
        )))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((chart::FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

fn image_view(
    area: &Area,
    index: usize,
    camera: &RigCamera,
    corners: &[Vector3<f64>; 8],
) -> Result<(), DrawError> {
    let (w, h) = (camera.width, camera.height);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("image of camera {} ({w} x {h} px)", index + 1),
            (chart::FONT, 14),
        )
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..w - 0.5, h - 0.5..-0.5)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(4)
        .x_desc("u (px)")
        .y_desc("v (px)")
        .draw()?;
    let projected: Vec<Option<(f64, f64)>> = corners
        .iter()
        .map(|p| camera.camera.project(p).map(|px| (px.x, px.y)))
        .collect();
    chart.draw_series(edges().filter_map(|(a, b)| {
        let (pa, pb) = (projected[a]?, projected[b]?);
        Some(PathElement::new(vec![pa, pb], BOX_COLOUR.stroke_width(2)))
    }))?;
    Ok(())
}
